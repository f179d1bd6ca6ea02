"""Silhouette consistency of canonical points: the share of training views whose mask holds a point.

The NeRF trains inside a loose visual hull (a fraction of the frames, dilated masks) so that a swinging garment is
not cut away; its density fills part of the slack with a fuzzy outer layer. A point that the training
silhouettes rule out in many views is that layer, not the subject: distill drops voxels held by fewer than a
share of the views, tested against masks dilated by a pixel (docs/experiments/pgi-silhouette-consistency.md).

The views vote with the 4D NeRF sampler's heading weights (`smaga.nerf4d.heading_weights`): a monocular
video sees its subject mostly from the front, and only the few side-on views rule out a layer in front of the
trunk; counted one vote each, they are outvoted (docs/experiments/pgi-silhouette-balance.md).
"""

from __future__ import annotations

import torch

from smaga.nerf4d import SkeletonWarp, Views, heading_weights, held, mask_votes, view_headings


def silhouette_votes(x: torch.Tensor, warp: SkeletonWarp, views: Views, dilate_px: int, balance: float = 0.0,
                     bins: int = 12) -> tuple[torch.Tensor, float]:
    """The training views' votes for canonical points [N, 3] being inside their dilated masks, carried into each
    view by the skeleton warp the NeRF was trained with (`smaga.distill.depth.warp_of`; a view whose image a
    point leaves cannot rule it out): [N] float64 and the votes' total. A view's vote is count^-balance, count =
    the views in its one of `bins` heading sectors (0: one vote each; 1: every occupied sector holds the same
    vote)."""
    votes = heading_weights(view_headings(warp, views), bins, balance)
    w = warp.canonical_weights(x)
    return mask_votes(lambda v: warp.forward(x, int(views.times[v]), w), views.cams, views.mask.numpy(), dilate_px,
                      weights=votes)


def silhouette_consistent(x: torch.Tensor, warp: SkeletonWarp, views: Views, fraction: float,
                          dilate_px: int, balance: float = 0.0, bins: int = 12) -> torch.Tensor:
    """[N] bool: canonical points [N, 3] inside the dilated mask in at least `fraction` of the training views'
    votes (`silhouette_votes`; the hull's test, `smaga.nerf4d.held`)."""
    return held(*silhouette_votes(x, warp, views, dilate_px, balance, bins), fraction)
