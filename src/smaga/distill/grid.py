"""From a trained 4D NeRF to canonical Gaussians: time-averaged density and clustering.

sigma_bar(x) = 1/K sum_k sigma(x, t_k) over K evenly spaced training frames, on a canonical voxel grid. The
canonical density is time-dependent (K-Planes space-time planes), so the average keeps what is there at every
frame and lowers what only some frames show (docs/pgi.md).
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial import cKDTree
from tqdm import tqdm

from smaga.errors import SmagaError
from smaga.nerf4d import NeRF4D


def frame_samples(n_times: int, k: int) -> torch.Tensor:
    """[K] evenly spaced view indices out of n_times (all of them when k <= 0 or k >= n_times)."""
    if k <= 0 or k >= n_times:
        return torch.arange(n_times)
    return torch.as_tensor(np.unique(np.round(np.linspace(0, n_times - 1, k)).astype(np.int64)))


@torch.no_grad()
def time_averaged_density(model: NeRF4D, points: torch.Tensor, times: torch.Tensor, chunk: int = 65536) -> torch.Tensor:
    """Canonical points [P, 3] -> mean density [P] (1/m) over the view indices `times` [K]."""
    assert points.ndim == 2 and points.shape[1] == 3, f"points {tuple(points.shape)} != [P, 3]"
    assert times.ndim == 1 and len(times) > 0, f"times {tuple(times.shape)} != [K], K > 0"
    out = torch.zeros(points.shape[0], device=points.device)
    times = times.to(points.device)
    per = max(chunk // len(times), 1)  # points per chunk, so that a chunk holds `chunk` (point, time) pairs
    for s in tqdm(range(0, points.shape[0], per), desc="distill: density", unit="chunk", mininterval=5.0):
        x = points[s : s + per]
        xs = x[:, None].expand(-1, len(times), 3).reshape(-1, 3)
        ts = times[None].expand(x.shape[0], -1).reshape(-1)
        out[s : s + per] = model.canonical(xs, ts)[0].reshape(x.shape[0], len(times)).mean(1)
    return out


def _cells(points: np.ndarray, lo: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Cell label of every point and the number of cells for cubic cells of side `size` anchored at `lo`."""
    keys = np.floor((points - lo) / size).astype(np.int64)
    _, labels = np.unique(keys, axis=0, return_inverse=True)
    labels = labels.reshape(-1)
    return labels, int(labels.max()) + 1


def voxel_clusters(points: np.ndarray, n: int, lo: np.ndarray, min_size: float) -> tuple[np.ndarray, float]:
    """Group points [M, 3] into at most n cubic cells anchored at lo: labels [M] and the cell side used.

    The side is the smallest (>= min_size, to bisection precision) that gives at most n occupied cells.

    A voxel-grid reduction: deterministic, O(M log M) per trial, and it spreads centres evenly over the
    surface where k-means would need O(M n) per iteration.
    """
    assert points.ndim == 2 and points.shape[1] == 3, f"points {points.shape} != [M, 3]"
    if n < 1:
        raise SmagaError(f"distill: n_gaussians={n} must be >= 1")
    labels, count = _cells(points, lo, min_size)
    if count <= n:
        return labels, min_size
    # the largest side puts every point in cell 0, so the bisection always has a feasible upper end
    small, large = min_size, float((points - lo).max()) + min_size
    best, size = np.zeros(len(points), np.int64), large
    for _ in range(40):  # bisection on the cell side; 40 halvings reach float precision
        mid = 0.5 * (small + large)
        trial, count = _cells(points, lo, mid)
        if count <= n:
            large, best, size = mid, trial, mid
        else:
            small = mid
    return best, size


def cluster_means(values: np.ndarray, labels: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Weighted mean [K, C] of values [M, C] per label [M] (labels 0..K-1, all present)."""
    K = int(labels.max()) + 1
    w = np.bincount(labels, weights=weights, minlength=K)
    return np.stack([np.bincount(labels, weights=weights * values[:, c], minlength=K) for c in range(values.shape[1])], 1) / w[:, None]


def knn_scale(centres: np.ndarray, k: int = 3) -> np.ndarray:
    """[K] isotropic scale per centre: mean distance to its k nearest other centres (3DGS's initial scale)."""
    if len(centres) < 2:
        return np.full(len(centres), 0.01)
    kk = min(k, len(centres) - 1)
    d, _ = cKDTree(centres).query(centres, k=kk + 1)
    return np.maximum(d[:, 1:].mean(1), 1e-4)
