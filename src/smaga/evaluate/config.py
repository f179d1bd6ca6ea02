"""Schema of the `evaluate` stage: which methods and splits, and the image protocol (docs/evaluation.md)."""

from __future__ import annotations

from dataclasses import dataclass, field

from smaga.errors import SmagaError

MASK_MODES = ("full", "mask")
CROPS = ("none", "bbox")
BACKGROUNDS = ("black",)
LPIPS_MODES = ("auto", "off")


@dataclass
class SSIMConfig:
    """scikit-image `structural_similarity` settings; the defaults are the 3DGS / NeRF convention."""

    win_size: int = 11  # side of the (odd) comparison window, in pixels
    gaussian_weights: bool = True  # Gaussian-weighted window (Wang et al. 2004) instead of a uniform one
    sigma: float = 1.5  # std of the Gaussian window, pixels
    use_sample_covariance: bool = False  # population covariance, as in the original SSIM paper


@dataclass
class LpipsProxyConfig:
    """The multi-scale gradient-magnitude dissimilarity that stands in for LPIPS (docs/evaluation.md)."""

    scales: int = 3  # pyramid levels, each half the size of the previous one
    c: float = 0.0026  # GMSD's stability constant for [0, 1] images (170 / 255^2)


@dataclass
class MotionConfig:
    """Motion error: L1 between temporal differences of render and ground truth in the union mask."""

    spike_factor: float = 2.0  # a frame is a spike when its error exceeds this times the split's median


@dataclass
class EvaluateConfig:
    """Which renders to score and how; every field ends up in the `protocol` block of the metrics JSON."""

    # folders under data/renders/<subject>/; smad first and lbs second: the report and the presets compare them
    methods: list[str] = field(default_factory=lambda: ["smad", "lbs", "smad_c0"])
    splits: list[str] = field(default_factory=lambda: ["train", "test_pose", "test_view", "ood"])
    mask_mode: str = "full"  # full: every pixel | mask: only pixels in the union of gt mask and render coverage
    background: str = "black"  # the render contract's background; ground-truth frames share it
    crop: str = "none"  # none | bbox: crop to the split's gt-mask bounding box (per camera) plus crop_margin
    crop_margin: int = 4  # pixels added on each side of the bbox crop
    lpips: str = "auto"  # auto: real LPIPS when the `lpips` package and its backbone weights are local | off
    lpips_net: str = "alex"  # LPIPS backbone (alex | vgg | squeeze) when real LPIPS runs
    ssim: SSIMConfig = field(default_factory=SSIMConfig)
    lpips_proxy: LpipsProxyConfig = field(default_factory=LpipsProxyConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    tracking_k: int = 4  # centres each ground-truth vertex is tied to for the tracking errors

    def check(self) -> None:
        """Raise SmagaError naming the key when a choice is not one of the supported values."""
        for key, value, allowed in (
            ("evaluate.mask_mode", self.mask_mode, MASK_MODES),
            ("evaluate.crop", self.crop, CROPS),
            ("evaluate.background", self.background, BACKGROUNDS),
            ("evaluate.lpips", self.lpips, LPIPS_MODES),
        ):
            if value not in allowed:
                raise SmagaError(f"config key '{key}': '{value}' is not one of {list(allowed)}")
        if not self.methods:
            raise SmagaError("config key 'evaluate.methods': empty; name at least one folder of data/renders/")
        if self.ssim.win_size < 3 or self.ssim.win_size % 2 == 0:
            raise SmagaError(f"config key 'evaluate.ssim.win_size': {self.ssim.win_size} must be odd and >= 3")
        if self.tracking_k < 1:
            raise SmagaError(f"config key 'evaluate.tracking_k': {self.tracking_k} must be >= 1")
        if self.lpips_proxy.scales < 1:
            raise SmagaError(f"config key 'evaluate.lpips_proxy.scales': {self.lpips_proxy.scales} must be >= 1")
