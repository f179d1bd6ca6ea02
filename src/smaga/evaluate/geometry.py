"""3D error of a method's deformed Gaussian centres against the synthetic ground truth (docs/evaluation.md).

Per frame, in millimetres:
  garment_error_mm  mean over ground-truth garment vertices of the distance to the nearest centre
  body_error_mm     the same over ground-truth body vertices
  centre_error_mm   mean over centres of the distance to the nearest ground-truth vertex (body or garment)
The first two ask "is every part of the garment (body) covered where it really is" — a garment left behind
by LBS leaves its hem uncovered; the third asks "is every centre on the clothed surface" (floaters, tearing).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

MM = 1000.0


def _nearest_mean(queries: np.ndarray, points: np.ndarray) -> float:
    """Mean distance from each of `queries` [Q, 3] to its nearest neighbour in `points` [P, 3] (metres)."""
    assert queries.ndim == 2 and queries.shape[1] == 3, f"queries {queries.shape} != [Q, 3]"
    assert points.ndim == 2 and points.shape[1] == 3 and len(points), f"points {points.shape} != [P>0, 3]"
    if not len(queries):
        return 0.0
    dist, _ = cKDTree(points).query(queries, k=1)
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
    return {
        "garment_error_mm": MM * _nearest_mean(garment.astype(np.float64), centres.astype(np.float64)),
        "body_error_mm": MM * _nearest_mean(body.astype(np.float64), centres.astype(np.float64)),
        "centre_error_mm": MM * _nearest_mean(centres.astype(np.float64), surface),
    }
