"""Where the 4D NeRF's training rays terminate: the surface the images actually saw, per view and in canonical space.

Each training ray's median-weight sample (half of its alpha in front of it) is its termination point; its
canonical position (skeleton warp + learned residual, the very map the NeRF was trained through) is kept for
rays whose alpha exceeds one half. Thresholded voxels far from every such point are matter no training view
ever stopped at: floaters in the loose hull, the inside of a fuzzy solid. The same rays' camera depths are the
per-view depth maps that free-space carving (smaga.distill.carve) tests voxels against. See docs/pgi.md
("Distillation").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from tqdm import tqdm

from smaga.errors import SmagaError
from smaga.io.subject import PreparedSubject
from smaga.nerf4d import Grid, NeRF4D, SkeletonWarp, Views, gather_rays, render_rays, view_ranges


@dataclass
class RayDepths:
    """The training rays of K views, rendered once.

    points: [P, 3] canonical termination points of the rays with alpha > 0.5.
    depth: [K, H*W] camera depth of each pixel's termination point; +inf where the ray did not terminate
        (alpha <= 0.5, or a pixel the hull does not cover, which the NeRF renders empty by construction).
    front: [K, H*W] camera depth where `front_quantile` of the ray's alpha has accumulated (equal to depth at
        0.5; +inf where depth is): where free-space carving stops.
    near, far: [K, H*W] the hull's depth range per pixel (near > far where the hull is absent).
    views: the K (camera, time) views; warp: the skeleton warp the NeRF was trained through.
    """

    points: np.ndarray
    depth: torch.Tensor
    front: torch.Tensor
    near: torch.Tensor
    far: torch.Tensor
    views: Views
    warp: SkeletonWarp


def warp_of(subject: PreparedSubject, meta: dict) -> SkeletonWarp:
    """The skeleton warp a 4D NeRF checkpoint was trained with (its provenance `meta`)."""
    # checkpoints up to commit 0429a94 record the retired skirt-aware weights, off as [0, 0] unless asked for
    inner, outer = (float(x) for x in meta.get("skin_skirt", (0.0, 0.0)))
    if outer > inner:
        raise SmagaError(f"{subject.name}: its 4D NeRF was trained with skirt-aware weights (skin_skirt {inner},"
                         f" {outer}), an option retired after commit 0429a94; retrain it with `smaga nerf4d`")
    return SkeletonWarp(subject.poses(), list(meta["frames"]), int(meta["skin_k"]), float(meta["skin_sigma"]))


@torch.no_grad()
def ray_depths(model: NeRF4D, warp: SkeletonWarp, train_views: Views, hull: Grid, hull_occ: torch.Tensor,
               views_used: torch.Tensor, samples: int, front_quantile: float = 0.5, chunk: int = 16384) -> RayDepths:
    """Render every hull-covered pixel of the given training views: termination points and depth maps.

    Args:
        warp, train_views: the checkpoint's skeleton warp (`warp_of`) and its (camera, frame) training views.
        views_used: [K] indices into train_views.
        samples: mid-point samples per ray between the hull's near and far depth.
        front_quantile: the share of a ray's alpha in front of its `front` depth.
    """
    assert views_used.ndim == 1, f"views_used {tuple(views_used.shape)} != [K]"
    views = train_views.select(views_used.tolist())
    near, far = view_ranges(warp, views, hull, hull_occ)
    depth = torch.full(near.shape, float("inf"))
    front = depth.clone()
    out = []
    for v in tqdm(range(len(views)), desc="distill: ray depths", unit="view", mininterval=5.0):
        pix = torch.nonzero(near[v] < far[v]).flatten()
        for s in range(0, len(pix), chunk):
            p = pix[s : s + chunk][None]
            o, d, n, f, _, _ = gather_rays(views, torch.tensor([v]), p, near, far)
            r = render_rays(model, warp, hull, hull_occ, o, d, n, f, views.times[v : v + 1], samples,
                            with_colour=False, with_surface=True, front_quantile=front_quantile)
            hit = r["alpha"][0] > 0.5
            out.append(r["surface"][0][hit])
            depth[v, p[0][hit]] = r["depth"][0][hit]
            front[v, p[0][hit]] = r["front_depth"][0][hit]
    points = torch.cat(out).numpy() if out else np.zeros((0, 3), np.float32)
    return RayDepths(points=points, depth=depth, front=front, near=near, far=far, views=views, warp=warp)

