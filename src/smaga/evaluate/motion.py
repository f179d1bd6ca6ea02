"""Motion error: how far a render's frame-to-frame change departs from the ground truth's (docs/evaluation.md).

For consecutive frames t-1, t of one sequence (as `splits.json` lists them) and one camera,

    e_t = mean over pixels p in U_t and the 3 channels of |(R_t - R_{t-1})(p) - (G_t - G_{t-1})(p)|

with R the render, G the ground truth and U_t the union of the ground-truth masks and the render coverage at
t-1 and t (0 when U_t is empty). The first frame of a sequence has no predecessor and no value. A constant
appearance error that moves with the person scores 0 (it is a temporal metric; PSNR covers appearance);
jitter, a frozen garment and late or early motion score high. A spike is a frame whose e_t exceeds `spike_factor` times the median e of the split.
"""

from __future__ import annotations

import numpy as np


def motion_error(
    pred_prev: np.ndarray, pred: np.ndarray, gt_prev: np.ndarray, gt: np.ndarray, union: np.ndarray
) -> float:
    """e_t for one camera and one frame pair.

    Args:
        pred_prev, pred, gt_prev, gt: [H, W, 3] float images in [0, 1] at t-1 and t.
        union: [H, W] bool, the union mask U_t.
    """
    assert pred.ndim == 3 and pred.shape[-1] == 3, f"pred {pred.shape} != [H, W, 3]"
    for name, arr in (("pred_prev", pred_prev), ("gt_prev", gt_prev), ("gt", gt)):
        assert arr.shape == pred.shape, f"{name} {arr.shape} != pred {pred.shape}"
    assert union.shape == pred.shape[:2] and union.dtype == bool, f"union {union.shape} {union.dtype}"
    if not union.any():
        return 0.0
    diff = (pred.astype(np.float64) - pred_prev) - (gt.astype(np.float64) - gt_prev)
    return float(np.abs(diff[union]).mean())


def summarise(errors: np.ndarray, spike_factor: float) -> dict[str, float]:
    """Mean, 95th percentile, max and spike count of the per-frame errors [F] of a split (F >= 1)."""
    assert errors.ndim == 1 and errors.size > 0, f"errors {errors.shape} must be a non-empty [F]"
    spikes = int((errors > spike_factor * float(np.median(errors))).sum())
    return {
        "motion_error": float(errors.mean()),
        "motion_error_p95": float(np.percentile(errors, 95)),
        "motion_error_max": float(errors.max()),
        "motion_spikes": spikes,
        "motion_frames": int(errors.size),
    }
