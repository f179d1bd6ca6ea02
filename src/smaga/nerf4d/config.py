"""Schema of the `nerf4d` stage (conf/nerf4d/default.yaml); the profiles scale the sizes."""

from __future__ import annotations

from dataclasses import dataclass, field

from smaga.errors import SmagaError


@dataclass
class NeRF4DConfig:
    """A deformable 4D NeRF trained on the `train` split; see docs/pgi.md for every choice.

    Options that measurements rejected were retired after commit 0429a94, the last to have them (the skirt-aware
    weights, the occupancy refinement, the SDF geometry, the across-view and motion-driven residuals, the
    progressive time window, sub-pixel jitter, the garment-aware penalty, the residual's own learning rate and
    wait, the distortion loss); docs/experiments/ records what each measured.
    """

    # skeleton-guided canonicalisation (distance-to-bone weights, smaga.body.bone_weights)
    skin_k: int = 4  # nearest bones sharing a point's weight
    skin_sigma: float = 0.08  # falloff length of the bone weights (metres); wide so skirts blend hips and legs
    bbox_margin: float = 0.45  # canonical box = canonical joints' box grown by this (metres), z clamped at 0
    # visual hull carved from the masks in canonical space
    hull_resolution: int = 64  # voxels along the box's longest side
    hull_min_fraction: float = 0.85  # a voxel survives when inside the (dilated) mask in this share of frames
    hull_dilate_px: int = 2  # mask dilation: tolerance for the garment's swing the skeleton does not explain
    # a pixel is foreground for carving when its soft mask reaches this (0.5: the mask's own edge); below 0.5,
    # when it exceeds it (0.01 keeps every pixel the silhouette touches: about half a pixel of growth)
    hull_mask_threshold: float = 0.5
    # K-Planes canonical field (density and colour; density modulated by space-time planes)
    plane_res: list[int] = field(default_factory=lambda: [32, 96])  # multi-scale spatial plane resolutions
    features: int = 8  # channels per plane and scale (cost grows with channels x planes, not resolution)
    hidden: int = 64  # width of the decoder MLP
    time_res: int = 64  # columns of the space-time planes (capped at the number of training frames)
    # residual deformation (an offset grid per time slice, zero at start and at the canonical frame)
    deform_res: int = 16  # offset grid points along each side of the canonical box
    # ray batches and sampling
    iterations: int = 2000
    rays: int = 1024  # rays per iteration
    views_per_batch: int = 16  # frames per iteration (rays split evenly between them)
    samples: int = 24  # samples per ray between the hull's near and far depth
    bg_fraction: float = 0.2  # share of rays from pixels inside the hull's footprint but outside the mask
    # views drawn with probability count^-heading_balance, count = the views whose camera heading in the
    # canonical body frame falls in the same one of heading_bins sectors (0: uniform; 1: every sector equally
    # often). The few side-on frames are what pins the trunk's depth (docs/experiments/pgi-heading-balance.md)
    heading_balance: float = 1.0
    heading_bins: int = 12
    # optimisation
    lr: float = 0.02
    lr_final_ratio: float = 0.05  # cosine decay to lr * this
    # loss weights
    w_rgb: float = 1.0
    w_alpha: float = 1.0
    w_sparsity: float = 0.002  # mean sample opacity: no density where nothing asks for it
    # binary term: mean 4 a (1 - a) of the sample opacities a, each sample empty or solid instead of the fog
    # that fills the loose hull (skirt_long: coverage 0.65 -> 0.87, precision 0.43 -> 0.48; docs/pgi.md)
    w_binary: float = 0.05
    binary_start: float = 0.3  # fraction of training before which it is off: the shape forms first
    w_occlusion: float = 0.05  # opacity of samples hidden behind the first surface: interiors empty into shells
    w_tv: float = 0.0005  # total variation of the spatial planes
    w_time_smooth: float = 0.001  # second difference along time of the space-time planes
    # space-time planes of the density toward 1: one shape that every (turning) view must agree on, unless the
    # images need a change (skirt_long: 0.0005 -> 0.05 raised coverage 0.89 -> 0.93, precision 0.65 -> 0.68)
    w_time_l1: float = 0.05
    w_deform: float = 10.0  # squared residual offset (m^2): strong, or the residual bends the body (docs/pgi.md)
    w_deform_tv: float = 1.0  # spatial smoothness of the offsets: a garment moves as a sheet, not as dust
    w_deform_time: float = 1.0  # second difference of the offsets along time: no jerks between frames
    # evaluation and logging
    # every k-th training frame rendered for the silhouette IoU (a diagnostic: at 1 it took about 4 of the
    # stage's 8 minutes over the default subject's 809 training frames, docs/experiments/benchmark-capture.md)
    iou_stride: int = 16
    log_every: int = 50  # DVCLive step every k iterations

    def check(self) -> None:
        """Raise SmagaError naming the field when a value is outside its domain."""
        for name in ("iterations", "rays", "views_per_batch", "samples"):
            if getattr(self, name) < 1:
                raise SmagaError(f"nerf4d.{name}: {getattr(self, name)} is not a count >= 1")
        if not 0.0 <= self.bg_fraction <= 1.0:
            raise SmagaError(f"nerf4d.bg_fraction: {self.bg_fraction} is not a share of the rays in [0, 1]")
        if not self.heading_balance >= 0:
            raise SmagaError(f"nerf4d.heading_balance: {self.heading_balance} is not an exponent >= 0 "
                             "(0: views drawn uniformly)")
        if self.heading_bins < 1:
            raise SmagaError(f"nerf4d.heading_bins: {self.heading_bins} is not a count of heading sectors >= 1")
