"""The 4D NeRF's training objective: photometric and silhouette errors plus the density's and the residual's
regularisers, each already weighted by its `nerf4d.w_*` (docs/pgi.md, "The 4D NeRF")."""

from __future__ import annotations

import torch

from smaga.nerf4d.config import NeRF4DConfig
from smaga.nerf4d.model import NeRF4D


def binary(opacity: torch.Tensor) -> torch.Tensor:
    """Mean 4 a (1 - a) over sample opacities: 1 for a half-transparent fog sample, 0 for empty or solid ones."""
    return (4.0 * opacity * (1.0 - opacity)).mean() if opacity.numel() else opacity.sum() * 0.0


def losses(model: NeRF4D, out: dict, rgb: torch.Tensor, mask: torch.Tensor, cfg: NeRF4DConfig,
           frac: float = 1.0) -> dict[str, torch.Tensor]:
    """Named loss terms (already weighted) of one batch (`render_rays`' `out` against the targets rgb [V, R, 3]
    and mask [V, R]) at `frac` of training; `total` is their sum."""
    zero = rgb.sum() * 0.0
    w_bin = cfg.w_binary if frac >= cfg.binary_start else 0.0
    evaluated = out["opacity"].numel() > 0
    terms = {
        "rgb": cfg.w_rgb * (out["rgb"] - rgb).pow(2).mean(),
        "alpha": cfg.w_alpha * (out["alpha"] - mask).pow(2).mean(),
        "binary": w_bin * binary(out["opacity"]),
        "sparsity": cfg.w_sparsity * out["opacity"].mean() if evaluated else zero,
        "occlusion": cfg.w_occlusion * (out["opacity"] * out["occluded"]).mean() if evaluated else zero,
        "deform": (cfg.w_deform * out["offset"].pow(2).sum(-1)).mean() if out["offset"].numel() else zero,
        "tv": cfg.w_tv * sum(p.tv() for p in model.field.planes()),
        "time_smooth": cfg.w_time_smooth * sum(p.time_smoothness() for p in model.field.planes()),
        "time_l1": cfg.w_time_l1 * sum(p.time_l1() for p in model.field.planes()),
        "deform_tv": cfg.w_deform_tv * model.deform.tv(),
        "deform_time": cfg.w_deform_time * model.deform.time_smoothness(),
    }
    terms["total"] = sum(terms.values())
    return terms
