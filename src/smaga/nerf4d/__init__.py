"""The `nerf4d` stage: a deformable 4D NeRF (skeleton-guided canonicalisation + learned residual, K-Planes field).

The public API, what other packages may import (`from smaga.nerf4d import ...`; docs/pgi.md):

- the training views and their rays: `Views`, `load_views`, `pixel_dirs`, `view_ranges`, `ray_pools`,
  `gather_rays`, `view_headings`, `heading_weights`;
- the skeleton warp `SkeletonWarp`, and the hull's grid and mask votes: `Grid`, `mask_votes`, `held`;
- a trained model: `NeRF4D`, `FieldSpec`, `render_rays`, `load_checkpoint`, `silhouette_iou`, and the stage's
  checkpoint's file name `CHECKPOINT`;
- training, for the experiments that retrain it: `Setup`, `setup`, `provenance`, `train`, `sample_rays`,
  `losses`.

Every name is imported on first access, so `smaga.config` (which imports `smaga.nerf4d.config`) never imports
torch through this package. No submodule shares a name with an exported function (the loop lives in
`training.py`, so `smaga.nerf4d.train` stays the function once the module is imported).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.nerf4d.hull import Grid, held, mask_votes
    from smaga.nerf4d.model import (CHECKPOINT, FieldSpec, NeRF4D, load_checkpoint, render_rays,
                                    silhouette_iou)
    from smaga.nerf4d.objective import losses
    from smaga.nerf4d.training import Setup, provenance, sample_rays, setup, train
    from smaga.nerf4d.views import (Views, gather_rays, heading_weights, load_views, pixel_dirs, ray_pools,
                                    view_headings, view_ranges)
    from smaga.nerf4d.warp import SkeletonWarp

__all__, __getattr__ = lazy_exports(__name__, {
    "hull": ("Grid", "held", "mask_votes"),
    "model": ("CHECKPOINT", "FieldSpec", "NeRF4D", "load_checkpoint", "render_rays", "silhouette_iou"),
    "objective": ("losses",),
    "training": ("Setup", "provenance", "sample_rays", "setup", "train"),
    "views": ("Views", "gather_rays", "heading_weights", "load_views", "pixel_dirs", "ray_pools", "view_headings",
              "view_ranges"),
    "warp": ("SkeletonWarp",),
})
