"""`smaga nerf4d`: train the 4D NeRF on the `train` split of a prepared subject.

Writes <root>/models/nerf4d/<subject>/: checkpoint.pt (networks, normalisation, visual hull), metrics.json
(silhouette IoU on the training frames, timings) and live/ (DVCLive training log).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass

import numpy as np
import torch

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.atomic import atomic_dir
from smaga.io.subject import PreparedSubject
from smaga.nerf4d.field import GEOMETRIES
from smaga.nerf4d.hull import Grid
from smaga.nerf4d.model import CHECKPOINT, RESIDUALS, FieldSpec, NeRF4D, save_checkpoint
from smaga.nerf4d.motion import motion_features
from smaga.nerf4d.train import Views, build_hull, load_views, silhouette_iou, train, view_ranges
from smaga.nerf4d.warp import SkeletonWarp

METRICS = "metrics.json"


def field_spec(cfg: SmagaConfig) -> FieldSpec:
    c = cfg.nerf4d
    if c.geometry not in GEOMETRIES:
        raise SmagaError(f"nerf4d.geometry={c.geometry!r}: not one of {', '.join(GEOMETRIES)}")
    if c.geometry == "sdf" and not 0 < c.sdf_beta_end <= c.sdf_beta_start:
        raise SmagaError(f"nerf4d.sdf_beta_start={c.sdf_beta_start}, sdf_beta_end={c.sdf_beta_end}:"
                         " need 0 < end <= start (metres)")
    if c.residual not in RESIDUALS:
        raise SmagaError(f"nerf4d.residual={c.residual!r}: not one of {', '.join(RESIDUALS)}")
    if c.residual == "motion" and any(tau < 1 for tau in c.motion_taus):
        raise SmagaError(f"nerf4d.motion_taus={list(c.motion_taus)}: moving averages need at least 1 frame each")
    return FieldSpec(list(c.plane_res), c.features, c.hidden, c.time_res, c.deform_res, c.geometry, c.residual,
                     [float(tau) for tau in c.motion_taus] if c.residual == "motion" else [])


@dataclass
class Setup:
    """What training starts from: the skeleton warp, the training views, the carved hull and its per-pixel depth
    ranges, and an untrained model, all on cfg.device."""

    warp: SkeletonWarp
    views: Views
    grid: Grid
    occ: torch.Tensor
    near: torch.Tensor
    far: torch.Tensor
    model: NeRF4D
    cameras: list[str]
    hull_seconds: float


def setup(cfg: SmagaConfig, subject: PreparedSubject) -> Setup:
    """Seed, warp, views, hull and an untrained model for `subject`'s `train` split (shared with `smaga bench pgi`)."""
    c = cfg.nerf4d
    split = subject.splits().get("train")
    if split is None or not split.frames:
        raise SmagaError(f"{subject.root / 'splits.json'}: no `train` split with frames")
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    start = time.perf_counter()
    warp = SkeletonWarp(subject.poses(), split.frames, c.skin_k, c.skin_sigma,
                        (c.skin_skirt_inner, c.skin_skirt_outer))
    views = load_views(subject, warp, split.cameras)
    grid, occ = build_hull(warp, views, c)
    near, far = view_ranges(warp, views, grid, occ)
    t_hull = time.perf_counter() - start
    box_lo = grid.lo
    box_hi = grid.lo + np.asarray(grid.shape) * grid.voxel
    # the hull and depth ranges are one-off CPU work; training and evaluation run on cfg.device
    device = torch.device(cfg.device)
    model = NeRF4D(field_spec(cfg), box_lo, box_hi, warp.n_views)
    if model.spec.residual == "motion":
        model.set_motion(motion_features(warp, [len(q.frames) for q in split.sequences], model.spec.motion_taus))
    return Setup(warp.to(device), views.to(device), grid, occ.to(device), near.to(device), far.to(device),
                 model.to(device), split.cameras, t_hull)


def provenance(cfg: SmagaConfig, subject: PreparedSubject, s: Setup) -> dict:
    """The checkpoint's `meta`: what distill needs to rebuild the warp and the views, and the config it came from."""
    c = cfg.nerf4d
    return {"subject": subject.name, "frames": s.warp.frames, "cameras": s.cameras,
            "skin_k": c.skin_k, "skin_sigma": c.skin_sigma,
            "skin_skirt": [c.skin_skirt_inner, c.skin_skirt_outer], "seed": cfg.seed, "config": asdict(c)}


def run(cfg: SmagaConfig) -> None:
    from dvclive import Live

    c = cfg.nerf4d
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    start = time.perf_counter()
    s = setup(cfg, subject)
    model, warp, views, grid, t_hull = s.model, s.warp, s.views, s.grid, s.hull_seconds
    out_dir = cfg.paths.models("nerf4d", subject.name)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    with atomic_dir(out_dir) as tmp:
        with Live(dir=str(tmp / "live"), dvcyaml=False, save_dvc_exp=False) as live:
            fit = train(model, warp, views, grid, s.occ, s.near, s.far, c, cfg.seed, live=live)
            last, occ, near, far = fit.last, fit.occ, fit.near, fit.far
            t_train = time.perf_counter() - start - t_hull
            ious = silhouette_iou(model, warp, views, grid, occ, near, far, c.samples, c.iou_stride)
            live.log_metric("eval/silhouette_iou", float(np.mean(ious)), plot=False)
        save_checkpoint(tmp / CHECKPOINT, model, grid, occ, provenance(cfg, subject, s))
        metrics = {
            "silhouette_iou_mean": float(np.mean(ious)),
            "silhouette_iou_min": float(np.min(ious)),
            "iou_frames": len(ious),
            "hull_voxels": int(occ.sum()),
            "hull_refinements": fit.refinements,
            "final_losses": last,
            "seconds": {"hull": t_hull, "train": t_train, "total": time.perf_counter() - start},
            "threads": cfg.threads,
        }
        (tmp / METRICS).write_text(json.dumps(metrics, indent=1))
    print(f"nerf4d: {subject.name}: silhouette IoU {metrics['silhouette_iou_mean']:.3f}, "
          f"{metrics['seconds']['total']:.0f} s")
