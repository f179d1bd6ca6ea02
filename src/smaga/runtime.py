"""Process-wide torch settings of a run: every stage and bench calls `configure_torch` before any work."""

from __future__ import annotations

import os

from smaga.errors import SmagaError

SLURM_CPUS = "SLURM_CPUS_PER_TASK"


def resolve_threads(threads: int) -> int:
    """The thread count a run uses: `threads` when positive; 0 (auto) gives SLURM_CPUS_PER_TASK when set, else
    the CPUs this process may run on (its affinity mask, which taskset and SLURM's cgroups narrow).

    Resolved here, at run time, so that params.yaml keeps the literal setting and stays the same on every machine.
    """
    if threads < 0:
        raise SmagaError(f"threads: {threads} < 0 (0 = the CPUs this job may use, N = exactly N)")
    if threads > 0:
        return threads
    slurm = os.environ.get(SLURM_CPUS, "").strip()
    if slurm:
        if not slurm.isdigit() or int(slurm) < 1:
            raise SmagaError(f"environment variable {SLURM_CPUS}: '{slurm}' is not a positive CPU count "
                             "(unset it, or set threads=N)")
        return int(slurm)
    return max(1, len(os.sched_getaffinity(0)))


def configure_torch(threads: int, device: str) -> None:
    """Thread count (`resolve_threads`: 0 = auto) and deterministic kernels.

    With two or more threads the CPU backward of a gather (x[idx], an index_put_ with accumulate) adds the
    rows of duplicate indices in thread-dependent order, so a seeded run moved in the last bits and, through
    the LBS baseline's densification, by tenths of a decibel. The deterministic kernels make a seed repeat to
    the bit on CPU; on other devices an op without one only warns (the brief asks for CPU determinism).
    Deterministic mode also fills every new tensor with NaN, a check for reads of uninitialised memory that
    changes no result and cost train-smad 14 % of its time: it is turned off.
    """
    import torch

    count = resolve_threads(threads)
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise SmagaError(f"device={device}: this torch build sees no CUDA device (torch {torch.__version__}); "
                         f"use device=cpu, or install a CUDA build on a GPU machine")
    torch.set_num_threads(count)
    torch.use_deterministic_algorithms(True, warn_only=device != "cpu")
    torch.utils.deterministic.fill_uninitialized_memory = False


def stop_unless_finite(stage: str, iteration: int, **values) -> None:
    """SmagaError (one line) when a loss or gradient norm of a training step is NaN or inf: a diverged run stops
    the stage, leaving its last checkpoint and its previous outputs as they were, instead of training on NaN."""
    import math

    bad = {k: float(v) for k, v in values.items() if not math.isfinite(float(v))}
    if bad:
        terms = ", ".join(f"{k} {v}" for k, v in bad.items())
        raise SmagaError(f"{stage}: {terms} at iteration {iteration}; stopped (previous outputs and the last "
                         f"checkpoint are kept; check the inputs for NaN and lower the learning rates)")
