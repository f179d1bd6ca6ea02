"""Schema of the `distill` stage (conf/distill/default.yaml); the profiles scale the sizes."""

from __future__ import annotations

from dataclasses import dataclass

from smaga.errors import SmagaError


@dataclass
class DistillConfig:
    """Personalised Gaussian initialisation from the 4D NeRF, plus the naked-template initialisation.

    `shell` (keep only voxels at most that deep inside the thresholded solid) was retired after commit 0429a94:
    it was off by default, and with the surface band it lowered both figures (skirt_long 0.684 / 0.428 ->
    0.566 / 0.283 coverage / precision, docs/pgi.md "Distillation").
    """

    grid_resolution: int = 128  # voxels along the longest side of the NeRF's canonical box
    time_samples: int = 32  # training frames averaged (evenly spaced; 0 = all of them)
    threshold: float = 5.0  # time-averaged density (1/m) a voxel must exceed (5/m: 8% opacity over 1.7 cm)
    # surface band: keep voxels within this distance (metres) of the canonicalised termination points of the
    # training rays (smaga.distill.depth); <= 0 disables
    surface_band: float = 0.03
    surface_frames: int = 32  # training views whose rays give termination points (evenly spaced; 0 = all)
    surface_samples: int = 48  # mid-point samples per ray for the termination points
    # free-space carving (smaga.distill.carve): drop voxels that the surface_frames views' rays pass through more
    # than carve_margin (metres) in front of their termination depth, in at least carve_fraction of the views
    # that observe them (pass through or stop within the margin); carve_margin <= 0 disables. On skirt_long
    # 3 cm / 0.2 raised precision 0.490 -> 0.550 at coverage 0.881 -> 0.886
    # (docs/experiments/pgi-free-space-carving.md); 0.5 since the residual is held small (commit 69337bc): with
    # a right warp, 0.2 cut the skirt's hem; 0.7 since the balanced silhouette test (commit 26efd78) removes
    # what carving removed, and more
    carve_margin: float = 0.03
    carve_fraction: float = 0.7
    # where a ray's free space ends: the depth at which this share of its alpha has accumulated (0.5: the
    # termination depth, the default before commit 3ccadcd). A fuzzy surface's median lies behind its front, so
    # carving up to it cut the true surface in the views that see it face on; 0.1 raised coverage by 0.04-0.14
    # on every preset for -0.002..+0.005 of precision (docs/experiments/pgi-carve-front.md)
    carve_quantile: float = 0.1
    # interior (smaga.distill.carve.interior): with carving on, also drop voxels that lie more than carve_margin
    # behind the rays' termination depth in at least this share of the views whose rays reach them; 0 disables.
    # 0.9 raised precision by 0.011-0.029 on every preset for 0.001-0.016 of coverage
    # (docs/experiments/pgi-interior.md; commit 3ccadcd)
    hidden_fraction: float = 0.9
    # silhouette consistency (smaga.distill.silhouette): drop voxels that project inside the masks, dilated by
    # silhouette_dilate_px, in fewer than silhouette_fraction of the training views; 0 disables. 0.95 / 1 px
    # raised precision by 0.06-0.08 on every preset for at most 0.007 of coverage
    # (docs/experiments/pgi-silhouette-consistency.md; commit ab429cd)
    silhouette_fraction: float = 0.95
    silhouette_dilate_px: int = 1
    # the views' votes in that test: count^-silhouette_balance, count = the views in the same one of
    # silhouette_bins heading sectors (the 4D NeRF sampler's weights; 0: one vote each). At 1, with carve_fraction
    # 0.7, precision rose by 0.040-0.061 on every preset (docs/experiments/pgi-silhouette-balance.md; commit
    # 26efd78)
    silhouette_balance: float = 1.0
    silhouette_bins: int = 12
    n_gaussians: int = 20000  # at most this many canonical Gaussians (voxel-grid clustering)
    template_gaussians: int = 20000  # Gaussians sampled on the body surface for template.ply
    opacity: float = 0.1  # initial opacity of every Gaussian (3DGS's usual start)
    eval_radius: float = 0.03  # metres: the coverage / precision distance of pgi_metrics.json

    def check(self) -> None:
        """Raise SmagaError naming the field when a value is outside its domain."""
        if not 0.0 < self.carve_fraction <= 1.0:
            raise SmagaError(f"distill.carve_fraction: {self.carve_fraction} is not a share of the observing views "
                             "in (0, 1]")
        if not 0.0 <= self.hidden_fraction <= 1.0:
            raise SmagaError(f"distill.hidden_fraction: {self.hidden_fraction} is not a share of the views in [0, 1]")
        if not self.silhouette_balance >= 0:
            raise SmagaError(f"distill.silhouette_balance: {self.silhouette_balance} is not an exponent >= 0 "
                             "(0: one vote per view)")
        if self.silhouette_bins < 1:
            raise SmagaError(f"distill.silhouette_bins: {self.silhouette_bins} is not a count of heading sectors >= 1")
        if not 0.0 < self.carve_quantile <= 0.5:
            raise SmagaError(f"distill.carve_quantile: {self.carve_quantile} is not a share of a ray's alpha in "
                             "(0, 0.5] (free space ends at or before the termination depth)")
