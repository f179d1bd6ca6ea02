"""How far the 4D NeRF's surfaces lie from the truth along the training rays (synthetic subjects only).

Precision at the canonical frame says *that* centres are off; this says *where*: each training ray's
termination depth (the median-weight sample, `smaga.distill.depth`) against the camera depth of the visible
ground-truth surface at that pixel and frame (z-buffer of body + garment by the benchmark's own rasteriser).
On skirt_long the error is mostly in front of the surface: one camera pins depth only through the frames'
consistency, which each frame's own shape can escape (docs/experiments/pgi-residual-penalty.md).
"""

from __future__ import annotations

import numpy as np
from tqdm import tqdm

from smaga.distill.depth import RayDepths
from smaga.scene import ClothedScene


def signed_depth_errors(rays: RayDepths, frames: list[int], scene: ClothedScene) -> tuple[np.ndarray, np.ndarray]:
    """NeRF minus ground-truth camera depth [P] (metres; negative: in front of the surface) of every pixel where
    both terminate, and [P] bool whether the ground truth there is the garment.

    frames: the global frame index of each of the warp's times (the checkpoint's meta["frames"]).
    """
    errors, garment = [], []
    for v, cam in enumerate(tqdm(rays.views.cams, desc="distill: depth errors", unit="view", mininterval=5.0)):
        frag = scene.fragments(cam, int(frames[int(rays.views.times[v])]))
        gt, face = frag.depth.reshape(-1), frag.face_id.reshape(-1)
        nerf = rays.depth[v].numpy().astype(np.float64)
        both = np.isfinite(nerf) & np.isfinite(gt)
        errors.append(nerf[both] - gt[both])
        garment.append(face[both] >= scene.n_body_faces)
    return np.concatenate(errors), np.concatenate(garment)


def depth_metrics(errors: np.ndarray, garment: np.ndarray, radius: float) -> dict[str, float]:
    """Shares of the rays within `radius` of the true depth, more than `radius` in front of it, and the median
    absolute error (metres), over all rays and over the garment's."""
    def share(x: np.ndarray) -> float:
        return float(x.mean()) if x.size else float("nan")

    out = {"depth_rays": int(errors.size), "depth_within": share(np.abs(errors) <= radius),
           "depth_in_front": share(errors < -radius),
           "depth_median_error": float(np.median(np.abs(errors))) if errors.size else float("nan")}
    out["depth_within_garment"] = share(np.abs(errors[garment]) <= radius)
    return out
