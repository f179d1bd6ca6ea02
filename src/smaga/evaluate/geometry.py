"""3D error of a method's deformed Gaussian centres against the synthetic ground truth (docs/evaluation.md).

Per frame, in millimetres:
  garment_error_mm  mean over ground-truth garment vertices of the distance to the nearest centre
  body_error_mm     the same over ground-truth body vertices
  centre_error_mm   mean over centres of the distance to the nearest ground-truth vertex (body or garment)
The first two ask "is every part of the garment (body) covered where it really is" — a garment left behind
by LBS leaves its hem uncovered; the third asks "is every centre on the clothed surface" (floaters, tearing).

Coverage does not say whether the centres follow: a cloud that covers the skirt scores well on every frame even
when its nodes lag the true motion. The tracking errors ask that (`tie`, `tracking_error`):
  garment_tracking_mm  each ground-truth garment vertex is tied once, at the split's first frame (the settled
                       rest pose every rollout starts from), to its `k` nearest centres; at every frame, the
                       distance between the vertex's displacement since then and the weighted mean displacement
                       of its tied centres
  body_tracking_mm     the same over body vertices
Displacements, not positions: the offset a method has at the tie (its coverage error) is left to the coverage
errors, so centres that follow the truth score 0 and frozen ones score the motion's amplitude.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

MM = 1000.0
TIE_EPS = 1e-3  # metres added to each tie distance, so a centre on the vertex does not take an infinite weight


def _nearest_mean(queries: np.ndarray, tree: cKDTree) -> float:
    """Mean distance from each of `queries` [Q, 3] to its nearest neighbour among the tree's points (metres)."""
    assert queries.ndim == 2 and queries.shape[1] == 3, f"queries {queries.shape} != [Q, 3]"
    if not len(queries):
        return 0.0
    dist, _ = tree.query(queries, k=1, workers=-1)  # exact at any worker count: queries are independent
    return float(dist.mean())


def frame_errors(centres: np.ndarray, garment: np.ndarray, body: np.ndarray) -> dict[str, float]:
    """The three errors of one frame.

    Args:
        centres: [N, 3] deformed Gaussian centres (world, metres).
        garment: [Vg, 3] ground-truth garment vertices at that frame.
        body: [Vb, 3] ground-truth body vertices at that frame.
    """
    assert centres.ndim == 2 and centres.shape[1] == 3 and len(centres), f"centres {centres.shape} != [N>0, 3]"
    surface = np.concatenate([garment, body]).astype(np.float64)
    tree = cKDTree(centres.astype(np.float64))  # built once for both coverage queries
    return {
        "garment_error_mm": MM * _nearest_mean(garment.astype(np.float64), tree),
        "body_error_mm": MM * _nearest_mean(body.astype(np.float64), tree),
        "centre_error_mm": MM * _nearest_mean(centres.astype(np.float64), cKDTree(surface)),
    }


@dataclass(frozen=True)
class Ties:
    """Each vertex's `k` nearest centres at the tie frame and their normalised inverse-distance weights."""

    index: np.ndarray  # [V, k] int, rows of the centres
    weight: np.ndarray  # [V, k] float64, each row sums to 1


def tie(vertices: np.ndarray, centres: np.ndarray, k: int) -> Ties:
    """Tie `vertices` [V, 3] to their `k` nearest of `centres` [N, 3] (both at the tie frame)."""
    assert vertices.ndim == 2 and vertices.shape[1] == 3, f"vertices {vertices.shape} != [V, 3]"
    assert centres.ndim == 2 and centres.shape[1] == 3 and len(centres), f"centres {centres.shape} != [N>0, 3]"
    k = min(k, len(centres))
    dist, index = cKDTree(centres.astype(np.float64)).query(vertices.astype(np.float64), k=k)
    dist, index = dist.reshape(len(vertices), k), index.reshape(len(vertices), k)
    weight = 1.0 / (dist + TIE_EPS)
    return Ties(index, weight / weight.sum(1, keepdims=True))


def tracking_error(ties: Ties, vertices0: np.ndarray, centres0: np.ndarray, vertices: np.ndarray,
                   centres: np.ndarray) -> float:
    """Mean over vertices of |vertex displacement - weighted displacement of its tied centres| (metres).

    Args:
        ties: from `tie(vertices0, centres0, k)`.
        vertices0, centres0: [V, 3], [N, 3] at the tie frame; vertices, centres: the same at the scored frame.
    """
    assert vertices.shape == vertices0.shape and centres.shape == centres0.shape, (
        f"vertices {vertices.shape} vs {vertices0.shape}, centres {centres.shape} vs {centres0.shape}")
    moved = (centres.astype(np.float64) - centres0.astype(np.float64))[ties.index]  # [V, k, 3]
    followed = (ties.weight[..., None] * moved).sum(1)
    residual = vertices.astype(np.float64) - vertices0.astype(np.float64) - followed
    return float(np.linalg.norm(residual, axis=-1).mean()) if len(residual) else 0.0
