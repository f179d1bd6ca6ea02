"""Schema of the `nerf4d` stage (conf/nerf4d/default.yaml); the profiles scale the sizes."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class NeRF4DConfig:
    """A deformable 4D NeRF trained on the `train` split; see docs/pgi.md for every choice."""

    # skeleton-guided canonicalisation (distance-to-bone weights, smaga.body.bone_weights)
    skin_k: int = 4  # nearest bones sharing a point's weight
    skin_sigma: float = 0.08  # falloff length of the bone weights (metres); wide so skirts blend hips and legs
    # skirt-aware weights (smaga.body.bone_weights.skirt_weights): a point farther than skin_skirt_inner from
    # every leg bone hands its leg weight to the root, fully beyond skin_skirt_outer; outer <= inner disables
    # (default off: it lowered IoU and coverage on skirt_long, docs/pgi.md "Status"; try 0.08 / 0.14)
    skin_skirt_inner: float = 0.0  # metres, about a thigh's radius: the leg's own skin keeps leg weights
    skin_skirt_outer: float = 0.0
    bbox_margin: float = 0.45  # canonical box = canonical joints' box grown by this (metres), z clamped at 0
    # visual hull carved from the masks in canonical space
    hull_resolution: int = 64  # voxels along the box's longest side
    hull_min_fraction: float = 0.85  # a voxel survives when inside the (dilated) mask in this share of frames
    hull_dilate_px: int = 2  # mask dilation: tolerance for the garment's swing the skeleton does not explain
    # a pixel is foreground for carving when its soft mask reaches this (0.5: the mask's own edge); below 0.5,
    # when it exceeds it (0.01 keeps every pixel the silhouette touches: about half a pixel of growth)
    hull_mask_threshold: float = 0.5
    # occupancy refinement (smaga.nerf4d.prune): after these fractions of training, hull voxels whose opacity
    # stays below hull_prune_opacity at every one of hull_prune_times frames go, survivors grow back by a margin
    # (default off: on skirt_long the field's low density fills the hull, so it removed 1 % of it; docs/pgi.md)
    hull_prune_at: list[float] = field(default_factory=list)
    hull_prune_opacity: float = 0.02  # of one voxel: 1 - exp(-sigma * voxel)
    hull_prune_margin: int = 1  # voxels
    hull_prune_times: int = 16
    # K-Planes canonical field (density and colour; density modulated by space-time planes)
    plane_res: list[int] = field(default_factory=lambda: [32, 96])  # multi-scale spatial plane resolutions
    features: int = 8  # channels per plane and scale (cost grows with channels x planes, not resolution)
    hidden: int = 64  # width of the decoder MLP
    # "density": the MLP decodes a free density; "sdf": a signed distance turned into VolSDF's Laplace density
    # (sharp surfaces, no fog; docs/pgi.md "An SDF-based density"), its sharpness beta (metres) annealed
    # geometrically from sdf_beta_start to sdf_beta_end, with an eikonal term on numerical gradients
    geometry: str = "density"
    sdf_beta_start: float = 0.05
    sdf_beta_end: float = 0.01
    w_eikonal: float = 0.1  # mean (|grad sdf| - 1)^2
    eikonal_points: int = 1024  # in-hull samples of each batch the eikonal term is evaluated at
    eikonal_eps: float = 0.01  # metres: the central differences' step
    time_res: int = 64  # columns of the space-time planes (capped at the number of training frames)
    # residual deformation (an offset grid per time slice, zero at start and at the canonical frame)
    deform_res: int = 16  # offset grid points along each side of the canonical box
    # "free": a 3D offset; "across_view": its component along the view's ray at the point is removed, so the
    # residual may carry a swing across the rays (what the silhouettes see) but never give a frame its own
    # depth (smaga.nerf4d.model; docs/pgi.md "What the residual learns": it did not help)
    # "motion": delta(x, t) = sum_k z_k(t) B_k(x), linear in the root's recent motion z(t) (velocities and
    # their moving averages over motion_taus frames, gravity; smaga.nerf4d.motion): a swing driven by the
    # pelvis, with no per-frame freedom (docs/pgi.md "A motion-driven residual")
    residual: str = "free"
    motion_taus: list[float] = field(default_factory=lambda: [3.0, 8.0, 20.0])
    # ray batches and sampling
    iterations: int = 2000
    rays: int = 1024  # rays per iteration
    views_per_batch: int = 16  # frames per iteration (rays split evenly between them)
    samples: int = 24  # samples per ray between the hull's near and far depth
    # progressive time window (default off): batches draw only views up to a time that grows linearly from
    # progressive_window of the frames (from the canonical one) to all of them by progressive_until of training,
    # so the canonical shape forms from the frames near the canonical one and later frames must deform to it
    # (docs/pgi.md "What the residual learns": it did not help)
    progressive_until: float = 0.0
    progressive_window: float = 0.1
    # with the window: each time slice of the residual that the window admits starts from the offsets of the last
    # slice admitted before it instead of from zero, so the swing is tracked frame by frame (a free or across-view
    # residual only; default off: it did not learn the swing, docs/pgi.md "The swing, a minimum of its own")
    progressive_carry: bool = False
    bg_fraction: float = 0.2  # share of rays from pixels inside the hull's footprint but outside the mask
    # views drawn with probability count^-heading_balance, count = the views whose camera heading in the
    # canonical body frame falls in the same one of heading_bins sectors (0: uniform; 1: every sector equally
    # often). The few side-on frames are what pins the trunk's depth (docs/pgi.md "Balancing the headings")
    heading_balance: float = 1.0
    heading_bins: int = 12
    # each training ray through a uniform random point of its pixel instead of its centre: the frames and masks
    # are pixel averages (anti-aliased), which a sharp surface matches in expectation only over the pixel's area;
    # through the centres the fit needs a fuzzy halo for the partial alpha of every silhouette pixel
    pixel_jitter: bool = False
    # optimisation
    lr: float = 0.02
    lr_final_ratio: float = 0.05  # cosine decay to lr * this
    # the residual's learning rate as a share of lr (times its module's own scale), and the share of training
    # before it moves at all: Adam steps every offset by about lr metres whatever its gradient's size, so a
    # residual whose gradients are noise while the field forms random-walks by centimetres (defaults 1 and 0: from
    # the skeleton's warp neither learns the swing; from the truth's, 0.1 and 0.5 hold it, docs/pgi.md "The swing,
    # a minimum of its own")
    deform_lr: float = 1.0
    deform_start: float = 0.0
    # loss weights
    w_rgb: float = 1.0
    w_alpha: float = 1.0
    w_sparsity: float = 0.002  # mean sample opacity: no density where nothing asks for it
    w_distortion: float = 0.0  # mip-NeRF 360 distortion (metres): each ray's weight gathers on one surface
    distortion_start: float = 0.0  # fraction of training before which the distortion term is off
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
    # garment-aware residual (default off): the squared-offset weight falls from w_deform to w_deform_far with
    # the sample's distance to the nearest canonical bone, smoothstep over [deform_body_radius, + deform_release]
    # metres, so the body keeps the skeleton's warp and a hem far from every bone may swing; radius <= 0: off
    deform_body_radius: float = 0.0
    deform_release: float = 0.08
    w_deform_far: float = 0.1
    w_deform_tv: float = 1.0  # spatial smoothness of the offsets: a garment moves as a sheet, not as dust
    w_deform_time: float = 1.0  # second difference of the offsets along time: no jerks between frames
    # evaluation and logging
    iou_stride: int = 1  # every k-th training frame rendered for the silhouette IoU
    log_every: int = 50  # DVCLive step every k iterations
