"""PGI with the ground truth's deformation (`smaga bench pgi`, synthetic subjects).

The pipeline's 4D NeRF learns its residual deformation from the images, and on the skirts it does not learn the
swing (docs/pgi.md, "What the residual learns"). This bench asks what the PGI bar's figures would be if it did.
The `truth` row trains the 4D NeRF exactly as `smaga nerf4d` does (same config, seed, hull and schedule), except
that before training its residual is fitted to the ground-truth motion of every training view but the canonical
one (garment and body vertices, as `smaga bench warp`'s third row) and then frozen. The canonical field learns
through that deformation, and `smaga distill`'s code turns it into Gaussians. The `learned` row is the
pipeline's own path, run in the same process as the baseline. The `started` row fits the residual to the truth
as `truth` does, then trains it like `learned`: whether the objective holds the truth once it is there. Each row
also scores the training objective's terms on the same fresh batches (`objective`: which deformation the
objective prefers) and where its trained warp puts the ground-truth vertices (`warp_error`, as `smaga bench
warp`). Nothing is written: the models live in memory. With `--frontier`, each row's model is also swept
through distill's rules (`smaga.bench.frontier`). See docs/pgi.md ("The true deformation", "The swing, a
minimum of its own").
"""

from __future__ import annotations

import time

import numpy as np
import torch

from smaga.bench.frontier import combinations, sweep
from smaga.bench.warp import PARTS, Carried, carry, error_summary, fit_residual, vertex_subset
from smaga.config import SmagaConfig
from smaga.distill.stage import distil
from smaga.errors import SmagaError
from smaga.io.subject import PreparedSubject
from smaga.nerf4d.model import NeRF4D, render_rays
from smaga.nerf4d.stage import Setup, provenance, setup
from smaga.nerf4d.train import (
    Fit,
    Views,
    deform_weights,
    gather_rays,
    losses,
    ray_pools,
    sample_rays,
    silhouette_iou,
    train,
)
from smaga.nerf4d.warp import SkeletonWarp

ROWS = ("learned", "truth", "started")  # started: fitted to the truth like `truth`, then trained like `learned`
# pgi_metrics.json's figures a row reports (the PGI bar's, and where the NeRF's rays end)
FIGURES = ("coverage_gaussians", "precision_gaussians", "silhouette_iou", "depth_within", "depth_within_garment",
           "depth_median_error", "n_gaussians")


def fit_truth(model: NeRF4D, warp: SkeletonWarp, views: Views, parts: list[np.ndarray], w_tv: float,
              w_time: float, iterations: int, lr: float, freeze: bool = True) -> dict[str, float]:
    """Set `model`'s residual to one fitted to the ground-truth motion of every training view but the canonical
    one, and with `freeze` freeze it (no gradient, so training leaves it as it is). parts: ground-truth vertices
    [T, n, 3] per part, indexed by global frame. Returns the fit's error {median_cm, p90_cm} at those vertices."""
    frames = [int(f) for f in warp.frames]
    carried = [carry(model, warp, views, verts, frames, list(range(1, len(views)))) for verts in parts]
    c = Carried(*(torch.cat([getattr(part, f) for part in carried]) for f in Carried.__dataclass_fields__))
    fitted = fit_residual(model, c.x_sk, c.eye_sk, c.times, c.target, w_tv, w_time, iterations, lr)
    model.deform.load_state_dict(fitted.deform.state_dict())
    model.deform.requires_grad_(not freeze)
    with torch.no_grad():
        return error_summary((c.target - model.offset(c.x_sk, c.times, c.eye_sk)).norm(dim=-1))


def warp_error(model: NeRF4D, warp: SkeletonWarp, views: Views, parts: list[np.ndarray],
               stride: int = 6) -> dict[str, float]:
    """Where the model's warp (skeleton + residual) puts the ground-truth vertices of every `stride`-th training
    view against their canonical-frame place, {part}_{median,p90}_cm (as `smaga bench warp`'s residual row)."""
    frames = [int(f) for f in warp.frames]
    out = {}
    for name, verts in zip(PARTS, parts):
        c = carry(model, warp, views, verts, frames, list(range(1, len(views), stride)))
        out |= {f"{name}_{k}": v for k, v in error_summary((c.target - c.offset).norm(dim=-1)).items()}
    return out


@torch.no_grad()
def objective(s: Setup, fit: Fit, cfg: SmagaConfig, batches: int = 32, seed: int = 1) -> dict[str, float]:
    """The training objective's terms (weighted, as `train` sums them at the end of training), averaged over
    `batches` fresh batches drawn uniformly over the views. The draws depend only on `seed`, so the rows are
    scored on the same rays: which deformation the objective prefers."""
    c = cfg.nerf4d
    gen = torch.Generator().manual_seed(seed)
    fg, bg = ray_pools(s.views, fit.near, fit.far)
    mean: dict[str, float] = {}
    for _ in range(batches):
        vids, pix = sample_rays(fg, bg, c, gen)
        o, d, n, f, rgb, mask = gather_rays(s.views, vids, pix, fit.near, fit.far)
        out = render_rays(s.model, s.warp, s.grid, fit.occ, o, d, n, f, s.views.times[vids.to(s.views.times.device)],
                          c.samples, generator=gen)
        for k, v in losses(s.model, out, rgb, mask, c, 1.0, deform_weights(out["x_sk"], s.warp, c)).items():
            mean[k] = mean.get(k, 0.0) + float(v) / batches
    return mean


def _row(cfg: SmagaConfig, subject: PreparedSubject, s: Setup, parts: list[np.ndarray],
         fit_error: dict[str, float] | None, grid: dict[str, list[float]] | None) -> dict:
    """Train `s.model` as `smaga nerf4d` does, distil it as `smaga distill` does; the row's figures, and with a
    `grid` the distillation's frontier on the trained model (`smaga.bench.frontier.sweep`)."""
    c = cfg.nerf4d
    before = {k: v.detach().clone() for k, v in s.model.deform.state_dict().items()}
    start = time.perf_counter()
    fit = train(s.model, s.warp, s.views, s.grid, s.occ, s.near, s.far, c, cfg.seed)
    seconds = time.perf_counter() - start
    ious = silhouette_iou(s.model, s.warp, s.views, s.grid, fit.occ, fit.near, fit.far, c.samples, c.iou_stride)
    terms = objective(s, fit, cfg)
    warped = warp_error(s.model, s.warp, s.views, parts)
    moved = max(float((v - before[k]).abs().max()) for k, v in s.model.deform.state_dict().items())
    meta = provenance(cfg, subject, s)
    _, _, summary = distil(cfg, s.model.cpu(), s.grid, fit.occ.cpu(), meta, subject, sum(ious) / len(ious))
    row = {k: float(summary[k]) for k in FIGURES if k in summary}
    row |= {"train_seconds": seconds, "residual_moved_cm": 100 * moved}
    row |= {f"objective_{k}": v for k, v in terms.items()}
    row |= {f"warp_{k}": v for k, v in warped.items()}
    if fit_error is not None:
        row |= {f"truth_fit_{k}": v for k, v in fit_error.items()}
    if grid is not None:
        row["frontier"] = sweep(cfg, s.model, s.grid, fit.occ.cpu(), meta, subject, grid)
    return row


def run(cfg: SmagaConfig, rows: list[str], iterations: int, lr: float = 0.02,
        grid: dict[str, list[float]] | None = None) -> dict[str, dict]:
    """{row: figures} for `cfg.subject`, rows among ROWS; with a `grid`, each row's distillation frontier too."""
    if not rows or any(r not in ROWS for r in rows):
        raise SmagaError(f"bench pgi: --rows {','.join(rows)}: expected some of {','.join(ROWS)}")
    if iterations <= 0:
        raise SmagaError("bench pgi: --iterations must be positive")
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    if not subject.has_gt():
        raise SmagaError(f"{subject.root / 'gt'}: bench pgi needs a synthetic subject's ground truth")
    cfg.distill.check()
    if grid is not None:
        combinations(cfg.distill, grid)  # a share out of its domain fails before any training
    parts = [vertex_subset(subject.gt(f"{p}_vertices")) for p in PARTS]
    out = {}
    for name in rows:
        s = setup(cfg, subject)  # seeds as the stage does: both rows start from the same untrained model
        fit_error = None
        if name != "learned":
            fit_error = fit_truth(s.model, s.warp, s.views, parts, cfg.nerf4d.w_deform_tv,
                                  cfg.nerf4d.w_deform_time, iterations, lr, freeze=name == "truth")
        out[name] = _row(cfg, subject, s, parts, fit_error, grid)
    return out
