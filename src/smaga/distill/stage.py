"""`smaga distill`: Personalised Gaussian Initialisation from the 4D NeRF, and the naked-template baseline.

Writes <root>/data/canonical/<subject>/:
  gaussians.ply      PGI: thresholded time-averaged density, clustered into at most N isotropic Gaussians
  template.ply       Gaussians sampled on the body template (`smaga template`) at the canonical frame
  pgi_metrics.json   counts; with gt/ (scoring only), coverage / precision and the 4D NeRF's silhouette IoU;
                     without it, "ground_truth": false
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import torch

from smaga.config import SmagaConfig
from smaga.distill.gaussians import distil
from smaga.io.atomic import atomic_dir
from smaga.io.ply import GaussianPly, write_ply
from smaga.io.subject import PreparedSubject
from smaga.io.outputs import SUMMARY
from smaga.nerf4d import CHECKPOINT, load_checkpoint

_SH_C0 = 0.28209479177387814  # degree-0 real spherical harmonic: rgb = 0.5 + C0 * f_dc


def write_gaussians(path: Path, g: dict[str, np.ndarray], opacity: float) -> None:
    """Isotropic, unrotated Gaussians as a standard 3DGS .ply (colour as the degree-0 SH coefficient)."""
    K = len(g["means"])
    rgb = np.clip(g["rgb"], 0.0, 1.0)
    write_ply(path, GaussianPly(
        means=g["means"],
        sh_dc=(rgb - 0.5) / _SH_C0,
        sh_rest=np.zeros((K, 0, 3)),
        opacity_logits=np.full(K, math.log(opacity / (1.0 - opacity))),
        log_scales=np.repeat(np.log(g["scale"])[:, None], 3, 1),
        quats=np.tile([1.0, 0.0, 0.0, 0.0], (K, 1)),
    ))


def _nerf_iou(path: Path) -> float:
    """The 4D NeRF's silhouette IoU from its stage summary (NaN where a run wrote none)."""
    if not path.is_file():
        return float("nan")
    return float(json.loads(path.read_text()).get("silhouette_iou_mean", float("nan")))


def run(cfg: SmagaConfig) -> None:
    c = cfg.distill  # its values were checked when the config was composed (DistillConfig.check)
    torch.manual_seed(cfg.seed)
    nerf_dir = cfg.paths.models("nerf4d", cfg.subject.name)
    model, hull, hull_occ, meta = load_checkpoint(nerf_dir / CHECKPOINT)
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    pgi, template, summary = distil(cfg, model, hull, hull_occ, meta, subject, _nerf_iou(cfg.paths.stage_report("nerf4d", subject.name) / SUMMARY))
    out = cfg.paths.canonical(subject.name)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_dir(out) as tmp:
        write_gaussians(tmp / "gaussians.ply", pgi, c.opacity)
        write_gaussians(tmp / "template.ply", template, c.opacity)
        (tmp / "pgi_metrics.json").write_text(json.dumps(summary, indent=1, allow_nan=True))
    parts = [f"{k} {v:.3f}" for k, v in summary.items() if isinstance(v, float) and math.isfinite(v)]
    print(f"distill: {subject.name}: {summary['n_gaussians']} Gaussians; " + ", ".join(parts))
