"""Silhouette consistency of canonical points: the share of training views whose mask holds a point.

The NeRF trains inside a loose visual hull (a fraction of the frames, dilated masks) so that a swinging garment is
not cut away; its density fills part of the slack with a fuzzy outer layer. A point that the training
silhouettes rule out in many views is that layer, not the subject: distill drops voxels held by fewer than a
share of the views, tested against masks dilated by a pixel (docs/pgi.md, "Silhouette consistency").
"""

from __future__ import annotations

import torch

from smaga.nerf4d.hull import carve
from smaga.nerf4d.train import Views
from smaga.nerf4d.warp import SkeletonWarp


def silhouette_consistent(x: torch.Tensor, warp: SkeletonWarp, views: Views, fraction: float,
                          dilate_px: int) -> torch.Tensor:
    """[N] bool: canonical points [N, 3] that project inside the dilated mask in at least `fraction` of the
    training views, carried into each by the skeleton warp the NeRF was trained with (`smaga.distill.depth.warp_of`;
    the hull's test, `smaga.nerf4d.hull.carve`: a view whose image a point leaves cannot rule it out)."""
    w = warp.canonical_weights(x)
    return carve(lambda v: warp.forward(x, int(views.times[v]), w), views.cams, views.mask.numpy(), fraction,
                 dilate_px)
