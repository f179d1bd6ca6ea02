"""Renderer benchmark: a full training step (projection + binning + forward + backward) per backend.

Each (cell, backend) runs in its own spawned process so that its peak RSS is its own, and so that the
pure-torch run cannot inflate the C++ figure. Both processes render the same seeded scene with the same
loss; the parent compares their images and gradients. On device=cuda the timed backend is gsplat and the
reference the C++ CPU rasterizer (the pure-torch one would take minutes at 40k Gaussians).
"""

from __future__ import annotations

import resource
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Any

import numpy as np

NAMES = ("means", "quats", "scales", "opacities", "colors")


def step_child(backend: str, n: int, size: int, threads: int, repeats: int, seed: int,
               device: str = "cpu") -> dict[str, Any]:
    """Time `repeats` training steps of one backend on `device` (after one warm-up); return timings, outputs
    (on the CPU), peak RSS and, on CUDA, peak device memory."""
    import torch

    from smaga.bench.scenes import avatar_scene
    from smaga.render import RenderConfig, render
    from smaga.runtime import configure_torch

    configure_torch(threads, device)  # the kernels the stages train with
    sc = avatar_scene(n, size, seed=seed)
    target = torch.rand(size, size, 3, generator=torch.Generator().manual_seed(seed + 1)).to(device)
    cfg = RenderConfig(backend=backend, tile_size=16 if backend == "gsplat" else RenderConfig.tile_size)
    leaves = [p.to(device).requires_grad_() for p in sc.params()]
    viewmat, K = sc.viewmat.to(device), sc.K.to(device)
    sync = torch.cuda.synchronize if device.startswith("cuda") else (lambda: None)

    def step():
        out = render(*leaves, viewmat, K, size, size, config=cfg)
        loss = (out.image - target).square().mean() + 0.1 * out.alpha.mean()
        grads = torch.autograd.grad(loss, leaves)
        sync()  # CUDA kernels run asynchronously: the step ends when they do
        return out, grads

    step()  # warm-up: loads the extension, first-touch allocations
    times, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        out, grads = step()
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return {
        "median_s": statistics.median(times),
        "median_cpu_s": statistics.median(cpu),
        "tile_pairs": tile_pairs(out.means2d.detach().cpu().numpy(), out.radii.cpu().numpy(), size, size,
                                 cfg.tile_size),
        "image": out.image.detach().cpu().numpy(),
        "grads": [g.cpu().numpy() for g in grads],
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "peak_device_mb": torch.cuda.max_memory_allocated() / 2**20 if device.startswith("cuda") else 0.0,
        "backend": out.backend,
    }


def tile_pairs(means2d: np.ndarray, radii: np.ndarray, width: int, height: int, tile: int) -> int:
    """The tile-Gaussian pairs a render bins: each visible Gaussian's screen rectangle (centre +- radius) in
    tiles, clipped to the image. The rule of the renderer's binning (smaga.render's pure-torch `bin_tiles`),
    computed here from what `render` returns so that the benchmark reads the renderer's public API only.

    means2d [..., N, 2] pixels, radii [..., N, 2] pixels (0 where culled).
    """
    lim = np.array([(width + tile - 1) // tile, (height + tile - 1) // tile])
    tm, tr = means2d.astype(np.float32) / tile, radii.astype(np.float32) / tile
    lo = np.minimum(np.floor(tm - tr).astype(np.int64).clip(min=0), lim)
    hi = np.minimum(np.ceil(tm + tr).astype(np.int64).clip(min=0), lim)
    size = (hi - lo).clip(min=0)
    return int((size[..., 0] * size[..., 1] * (radii > 0).all(-1)).sum())


def _in_child(*args: Any) -> dict[str, Any]:
    with ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn")) as pool:
        return pool.submit(step_child, *args).result()


def run_cell(n: int, size: int, threads: int, repeats: int, torch_repeats: int, seed: int = 0,
             device: str = "cpu") -> dict[str, Any]:
    """One benchmark cell: on cpu the C++ backend, with the pure-torch backend as baseline and oracle; on cuda
    gsplat, with the C++ backend (on the CPU) as baseline and oracle."""
    from smaga.render import RenderConfig

    if device == "cpu":
        cpp = _in_child("cpp", n, size, threads, repeats, seed)
        ref = _in_child("torch", n, size, threads, torch_repeats, seed)
        # the same step on one thread: how well the tiles spread over the threads (1.0 when threads is 1)
        one = cpp if threads == 1 else _in_child("cpp", n, size, 1, repeats, seed)
    else:
        cpp = _in_child("gsplat", n, size, threads, repeats, seed, device)  # the timed backend
        ref = _in_child("cpp", n, size, threads, torch_repeats, seed)
        one = cpp
    rel = {
        name: float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-30))
        for name, a, b in zip(NAMES, cpp["grads"], ref["grads"])
    }
    tile = RenderConfig().tile_size
    return {
        "n": n,
        "size": size,
        "threads": threads,
        "device": device,
        "backend": cpp["backend"],
        "reference_backend": ref["backend"],  # the torch_* fields below are this backend's
        "median_ms": round(cpp["median_s"] * 1e3, 2),
        "median_cpu_ms": round(cpp["median_cpu_s"] * 1e3, 2),  # all threads: robust to a busy machine
        "torch_median_ms": round(ref["median_s"] * 1e3, 2),
        "ratio_cpp_over_torch": round(cpp["median_s"] / ref["median_s"], 4),
        "speedup_vs_torch": round(ref["median_s"] / cpp["median_s"], 2),
        "one_thread_median_ms": round(one["median_s"] * 1e3, 2),
        "speedup_vs_one_thread": round(one["median_s"] / cpp["median_s"], 2),
        "max_abs_image_diff": float(np.abs(cpp["image"] - ref["image"]).max()),
        "max_rel_grad_diff": max(rel.values()),
        "rel_grad_diff": rel,
        "pixel_gaussian_pairs_per_s": round(cpp["tile_pairs"] * tile * tile / cpp["median_s"]),
        "peak_rss_mb": round(cpp["peak_rss_mb"], 1),
        "peak_device_mb": round(cpp["peak_device_mb"], 1),
        "torch_peak_rss_mb": round(ref["peak_rss_mb"], 1),
        "repeats": repeats,
        "torch_repeats": torch_repeats,
    }
