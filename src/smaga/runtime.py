"""Process-wide torch settings of a run: every stage and bench calls `configure_torch` before any work."""

from __future__ import annotations


def configure_torch(threads: int, device: str) -> None:
    """Thread count and deterministic kernels.

    With two or more threads the CPU backward of a gather (x[idx], an index_put_ with accumulate) adds the
    rows of duplicate indices in thread-dependent order, so a seeded run moved in the last bits and, through
    the LBS baseline's densification, by tenths of a decibel. The deterministic kernels make a seed repeat to
    the bit on CPU; on other devices an op without one only warns (the brief asks for CPU determinism).
    Deterministic mode also fills every new tensor with NaN, a check for reads of uninitialised memory that
    changes no result and cost train-smad 14 % of its time: it is turned off.
    """
    import torch

    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True, warn_only=device != "cpu")
    torch.utils.deterministic.fill_uninitialized_memory = False
