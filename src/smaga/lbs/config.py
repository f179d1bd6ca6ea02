"""Schema of the `train-lbs` stage (conf/lbs/default.yaml): the LBS baseline avatar (3DGS-Avatar / GART style).

Every field is read by the stage; `LbsConfig.check()` rejects values outside their domain.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from smaga.errors import SmagaError

SKINNING_MODES = ("field", "nearest")


@dataclass
class GaussiansConfig:
    """The canonical Gaussians sampled on the body template."""

    n_init: int = 8000  # Gaussians sampled area-uniformly on the template surface at the canonical frame
    init_opacity: float = 0.9  # initial opacity of every Gaussian (3DGS-Avatar: 0.1 on SMPL; GART: 0.9)
    # initial isotropic standard deviation = this times the mean nearest-neighbour spacing of the samples
    init_scale_factor: float = 1.0
    max_gaussians: int = 15000  # densification stops adding once the count reaches this


@dataclass
class SkinningConfig:
    """Where each Gaussian's skinning weights come from."""

    # field: a learned voxel grid of weight logits over the canonical box, initialised from and regularised
    # toward the template's nearest-vertex weights (GART's learnable grid; 3DGS-Avatar's skinning MLP).
    # nearest: the template's nearest-vertex weights of the Gaussian's current canonical position, not learned.
    mode: str = "field"
    grid_resolution: int = 32  # voxels along the longest side of the canonical box (field mode)
    padding: float = 0.1  # metres added around the template's bounding box (field mode)
    init_temperature: float = 20.0  # logits = temperature * weights at initialisation: softmax ~ the template
    reg_weight: float = 1.0  # weight of mean ||w_field(x) - w_template(x)||^2 at the Gaussians (field mode)
    reg_samples: int = 2048  # Gaussians per iteration at which that regulariser is evaluated (a rotating subset)


@dataclass
class NonRigidConfig:
    """Optional pose-conditioned non-rigid offsets applied in canonical space before skinning."""

    enabled: bool = True
    hidden: int = 64  # width of the MLP's hidden layers
    layers: int = 2  # hidden layers
    frequencies: int = 4  # positional-encoding octaves of the canonical position
    pose_latent: int = 16  # width of the linear embedding of the body pose (root orientation excluded)
    reg_weight: float = 1.0  # weight of mean ||dx||^2 / spacing^2 (keeps the offsets small, 3DGS-Avatar)
    lr: float = 1e-3  # Adam learning rate of the offset network


@dataclass
class DensifyConfig:
    """3DGS adaptive density control on the view-space positional gradient."""

    enabled: bool = True
    start: float = 0.1  # fraction of training after which densification starts
    stop: float = 0.6  # fraction of training after which it stops
    every: int = 100  # iterations between densify / prune steps
    grad_threshold: float = 0.0002  # mean |d loss / d means2d| (pixels^-1, 3DGS's 0.0002 at its image scale)
    split_scale: float = 0.01  # metres: larger Gaussians are split in two, smaller ones cloned
    prune_opacity: float = 0.02  # Gaussians below this opacity are removed at every densify step


@dataclass
class LbsTrainConfig:
    """Optimisation (Adam, one training frame per iteration)."""

    iterations: int = 2500
    lr_means: float = 1.6e-4  # metres per step scale (3DGS's position learning rate, scene extent ~1 m)
    lr_means_final: float = 1.6e-6  # exponential decay target of the position learning rate
    lr_scales: float = 5e-3  # log-scale
    lr_quats: float = 1e-3
    lr_opacity: float = 5e-2  # opacity logit
    lr_colors: float = 1e-2  # colour logit
    lr_skinning: float = 1e-2  # skinning-field logits
    checkpoint_every: int = 500  # iterations between checkpoints (resume picks up the latest)
    log_every: int = 20  # iterations between DVCLive log lines


@dataclass
class LbsConfig:
    """LBS baseline: template-bound Gaussians, linear blend skinning, optional pose-conditioned offsets."""

    # index into the train split's frames of the canonical frame (its world space is the canonical space)
    canonical_frame: int = 0
    resume: bool = True  # continue an interrupted run from its checkpoint (models/lbs/.<subject>.work-<key>/)
    render_splits: list[str] = field(default_factory=lambda: ["train", "test_pose", "test_view", "ood"])
    gaussians: GaussiansConfig = field(default_factory=GaussiansConfig)
    skinning: SkinningConfig = field(default_factory=SkinningConfig)
    non_rigid: NonRigidConfig = field(default_factory=NonRigidConfig)
    densify: DensifyConfig = field(default_factory=DensifyConfig)
    train: LbsTrainConfig = field(default_factory=LbsTrainConfig)

    def check(self) -> None:
        """Raise SmagaError naming the field when a value is outside its domain."""
        bad: list[str] = []
        if self.skinning.mode not in SKINNING_MODES:
            bad.append(f"lbs.skinning.mode: '{self.skinning.mode}' is not one of {', '.join(SKINNING_MODES)}")
        if self.gaussians.n_init < 1 or self.gaussians.max_gaussians < self.gaussians.n_init:
            bad.append("lbs.gaussians: need 1 <= n_init <= max_gaussians")
        if self.skinning.reg_samples < 1:
            bad.append(f"lbs.skinning.reg_samples: {self.skinning.reg_samples} < 1")
        if self.skinning.grid_resolution < 2:
            bad.append(f"lbs.skinning.grid_resolution: {self.skinning.grid_resolution} < 2")
        if self.train.iterations < 1:
            bad.append(f"lbs.train.iterations: {self.train.iterations} < 1")
        if not 0.0 <= self.densify.start <= self.densify.stop <= 1.0:
            bad.append("lbs.densify: need 0 <= start <= stop <= 1")
        if self.densify.every < 1 or self.train.checkpoint_every < 1 or self.train.log_every < 1:
            bad.append("lbs: densify.every, train.checkpoint_every and train.log_every must be >= 1")
        if self.canonical_frame < 0:
            bad.append(f"lbs.canonical_frame: {self.canonical_frame} < 0")
        if bad:
            raise SmagaError("; ".join(bad))
