"""PGI with the ground truth's deformation, beside the pipeline's own path (synthetic subjects).

`smaga experiment pgi [--rows learned,truth] [--iterations I] [--frontier [--grid RULE=V1,V2 ...]] [--threads T]
[--json] [overrides ...]` trains one 4D NeRF per row. The pipeline's 4D NeRF learns its residual deformation from
the images, and on the skirts it does not learn the swing (docs/experiments/pgi-residual-capacity.md). This
experiment asks what the PGI bar's figures would be if it did. The `truth` row trains the 4D NeRF exactly as
`smaga nerf4d` does (same config, seed, hull and schedule), except that before training its residual is fitted
to the ground-truth motion of every training view but the canonical one (garment and body vertices, as
`smaga experiment warp`'s third row) and then frozen. The canonical field learns through that deformation, and
`smaga distill`'s code turns it into Gaussians. The `learned` row is the pipeline's own path, run in the same
process as the baseline. Each row also scores the training objective's terms on the same fresh batches
(`objective`: which deformation the objective prefers) and where its trained warp puts the ground-truth vertices
(`warp_error`, as `smaga experiment warp`). Nothing is written: the models live in memory. With `--frontier`,
each row's model is also swept through distill's rules (smaga.experiments.frontier). See
docs/experiments/pgi-true-deformation.md.

The `started` row of commit 0429a94 (fitted to the truth, then trained) went with the options it was measured
with (`nerf4d.deform_lr`, `deform_start`), retired after that commit; its figures are in
docs/experiments/pgi-swing-minimum.md.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field

import numpy as np
import torch

from smaga.config import SmagaConfig
from smaga.distill import distil
from smaga.errors import SmagaError
from smaga.experiments.frontier import GRID_HELP, combinations, parse_grid, print_frontier, sweep
from smaga.experiments.warp import PARTS, Carried, carry, error_summary, fit_residual, vertex_subset
from smaga.io.subject import PreparedSubject
from smaga.nerf4d import (NeRF4D, Setup, SkeletonWarp, Views, gather_rays, losses, provenance, ray_pools,
                          render_rays, sample_rays, setup, silhouette_iou, train)

ROWS = ("learned", "truth")
# pgi_metrics.json's figures a row reports (the PGI bar's, and where the NeRF's rays end)
FIGURES = ("coverage_gaussians", "precision_gaussians", "silhouette_iou", "depth_within", "depth_within_garment",
           "depth_median_error", "n_gaussians")


@dataclass
class Config:
    """The experiment's own options (its flags); the pipeline's config comes from the trailing overrides."""

    rows: list[str] = field(default_factory=lambda: list(ROWS))  # some of ROWS, run in this order
    iterations: int = 600  # Adam steps of the residual fitted to the truth
    lr: float = 0.02  # the fit's learning rate (not a flag)
    frontier: bool = False  # also sweep each row's model through distill's rules
    grid: list[str] = field(default_factory=list)  # the sweep's RULE=V1,V2 specs (`frontier.parse_grid`)
    threads: int = 2  # torch intra-op threads
    json: bool = False  # print one JSON object instead of a table
    overrides: list[str] = field(default_factory=list)  # pipeline overrides, e.g. paths.root=DIR subject=dress

    def check(self) -> None:
        if not self.rows or any(r not in ROWS for r in self.rows):
            raise SmagaError(f"experiment pgi: --rows {','.join(self.rows)}: expected some of {','.join(ROWS)}")
        if self.iterations <= 0:
            raise SmagaError("experiment pgi: --iterations must be positive")
        if self.grid and not self.frontier:
            raise SmagaError("experiment pgi: --grid needs --frontier")


def fit_truth(model: NeRF4D, warp: SkeletonWarp, views: Views, parts: list[np.ndarray], w_tv: float,
              w_time: float, iterations: int, lr: float) -> dict[str, float]:
    """Set `model`'s residual to one fitted to the ground-truth motion of every training view but the canonical
    one, and freeze it (no gradient, so training leaves it as it is). parts: ground-truth vertices [T, n, 3] per
    part, indexed by global frame. Returns the fit's error {median_cm, p90_cm} at those vertices."""
    frames = [int(f) for f in warp.frames]
    carried = [carry(model, warp, views, verts, frames, list(range(1, len(views)))) for verts in parts]
    c = Carried(*(torch.cat([getattr(part, f) for part in carried]) for f in Carried.__dataclass_fields__))
    fitted = fit_residual(model, c.x_sk, c.times, c.target, w_tv, w_time, iterations, lr)
    model.deform.load_state_dict(fitted.deform.state_dict())
    model.deform.requires_grad_(False)
    with torch.no_grad():
        return error_summary((c.target - model.offset(c.x_sk, c.times)).norm(dim=-1))


def warp_error(model: NeRF4D, warp: SkeletonWarp, views: Views, parts: list[np.ndarray],
               stride: int = 6) -> dict[str, float]:
    """Where the model's warp (skeleton + residual) puts the ground-truth vertices of every `stride`-th training
    view against their canonical-frame place, {part}_{median,p90}_cm (as `smaga experiment warp`'s residual row)."""
    frames = [int(f) for f in warp.frames]
    out = {}
    for name, verts in zip(PARTS, parts):
        c = carry(model, warp, views, verts, frames, list(range(1, len(views), stride)))
        out |= {f"{name}_{k}": v for k, v in error_summary((c.target - c.offset).norm(dim=-1)).items()}
    return out


@torch.no_grad()
def objective(s: Setup, cfg: SmagaConfig, batches: int = 32, seed: int = 1) -> dict[str, float]:
    """The training objective's terms (weighted, as `train` sums them at the end of training), averaged over
    `batches` fresh batches drawn uniformly over the views. The draws depend only on `seed`, so the rows are
    scored on the same rays: which deformation the objective prefers."""
    c = cfg.nerf4d
    gen = torch.Generator().manual_seed(seed)
    fg, bg = ray_pools(s.views, s.near, s.far)
    mean: dict[str, float] = {}
    for _ in range(batches):
        vids, pix = sample_rays(fg, bg, c, gen)
        o, d, n, f, rgb, mask = gather_rays(s.views, vids, pix, s.near, s.far)
        out = render_rays(s.model, s.warp, s.grid, s.occ, o, d, n, f, s.views.times[vids.to(s.views.times.device)],
                          c.samples, generator=gen)
        for k, v in losses(s.model, out, rgb, mask, c, 1.0).items():
            mean[k] = mean.get(k, 0.0) + float(v) / batches
    return mean


def _row(cfg: SmagaConfig, subject: PreparedSubject, s: Setup, parts: list[np.ndarray],
         fit_error: dict[str, float] | None, grid: dict[str, list[float]] | None) -> dict:
    """Train `s.model` as `smaga nerf4d` does, distil it as `smaga distill` does; the row's figures, and with a
    `grid` the distillation's frontier on the trained model (`frontier.sweep`)."""
    c = cfg.nerf4d
    before = {k: v.detach().clone() for k, v in s.model.deform.state_dict().items()}
    start = time.perf_counter()
    train(s.model, s.warp, s.views, s.grid, s.occ, s.near, s.far, c, cfg.seed)
    seconds = time.perf_counter() - start
    ious = silhouette_iou(s.model, s.warp, s.views, s.grid, s.occ, s.near, s.far, c.samples, c.iou_stride)
    terms = objective(s, cfg)
    warped = warp_error(s.model, s.warp, s.views, parts)
    moved = max(float((v - before[k]).abs().max()) for k, v in s.model.deform.state_dict().items())
    meta = provenance(cfg, subject, s)
    _, _, summary = distil(cfg, s.model.cpu(), s.grid, s.occ.cpu(), meta, subject, sum(ious) / len(ious))
    row = {k: float(summary[k]) for k in FIGURES if k in summary}
    row |= {"train_seconds": seconds, "residual_moved_cm": 100 * moved}
    row |= {f"objective_{k}": v for k, v in terms.items()}
    row |= {f"warp_{k}": v for k, v in warped.items()}
    if fit_error is not None:
        row |= {f"truth_fit_{k}": v for k, v in fit_error.items()}
    if grid is not None:
        row["frontier"] = sweep(cfg, s.model, s.grid, s.occ.cpu(), meta, subject, grid)
    return row


def run(cfg: SmagaConfig, exp: Config) -> dict[str, dict]:
    """{row: figures} for `cfg.subject`, rows among ROWS; with `exp.frontier`, each row's distillation frontier
    too (over `exp.grid`)."""
    exp.check()
    grid = parse_grid(exp.grid) if exp.frontier else None
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    if not subject.has_gt():
        raise SmagaError(f"{subject.root / 'gt'}: experiment pgi needs a synthetic subject's ground truth")
    cfg.distill.check()
    if grid is not None:
        combinations(cfg.distill, grid)  # a share out of its domain fails before any training
    parts = [vertex_subset(subject.gt(f"{p}_vertices")) for p in PARTS]
    out = {}
    for name in exp.rows:
        s = setup(cfg, subject)  # seeds as the stage does: both rows start from the same untrained model
        fit_error = None
        if name == "truth":
            fit_error = fit_truth(s.model, s.warp, s.views, parts, cfg.nerf4d.w_deform_tv, cfg.nerf4d.w_deform_time,
                                  exp.iterations, exp.lr)
        out[name] = _row(cfg, subject, s, parts, fit_error, grid)
    return out


def parse_args(argv: list[str]) -> Config:
    p = argparse.ArgumentParser(prog="smaga experiment pgi", description="PGI's figures with the 4D NeRF's residual "
                                "fitted to the ground truth's motion and frozen, beside the learned one (synthetic "
                                "subjects; trains one 4D NeRF per row)")
    p.add_argument("--rows", default=",".join(ROWS),
                   help="learned (the pipeline's path) and/or truth (the residual fitted to the ground truth, then "
                   "frozen), comma-separated")
    p.add_argument("--iterations", type=int, default=Config.iterations,
                   help="Adam steps of the residual fitted to the truth")
    p.add_argument("--frontier", action="store_true", help="also sweep each row's model through distill's rules")
    p.add_argument("--threads", type=int, default=Config.threads, help="torch intra-op threads")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--grid", action="append", default=[], metavar="RULE=V1,V2", help=GRID_HELP)
    p.add_argument("overrides", nargs="*", help="config overrides, e.g. paths.root=DIR subject=skirt_long")
    a = p.parse_args(argv)
    return Config(rows=[r for r in a.rows.split(",") if r], iterations=a.iterations, frontier=a.frontier,
                  grid=list(a.grid), threads=a.threads, json=a.json, overrides=list(a.overrides))


def main(argv: list[str]) -> None:
    from smaga.experiments.cli import pipeline_config, print_json

    exp = parse_args(argv)
    exp.check()
    if exp.frontier:
        parse_grid(exp.grid)  # a bad spec fails before the config is composed
    cfg = pipeline_config("pgi", exp.overrides, exp.threads)
    res = run(cfg, exp)
    if exp.json:
        return print_json(res)
    print(f"{cfg.subject.name}: PGI at the canonical frame, the 4D NeRF's residual learned or fitted to the ground "
          "truth and frozen")
    for name, r in res.items():
        fit = (f"  truth fit {r['truth_fit_median_cm']:.1f} / {r['truth_fit_p90_cm']:.1f} cm"
               if "truth_fit_median_cm" in r else "")
        print(f"{name:>8}: coverage {r['coverage_gaussians']:.3f}  precision {r['precision_gaussians']:.3f}"
              f"  IoU {r['silhouette_iou']:.3f}  rays within 3 cm {r.get('depth_within', float('nan')):.3f}"
              f" (garment {r.get('depth_within_garment', float('nan')):.3f})  residual moved"
              f" {r['residual_moved_cm']:.2f} cm  {r['train_seconds']:.0f} s{fit}")
        print(f"{'':>8}  objective on 32 shared batches: rgb {r['objective_rgb']:.5f}  alpha {r['objective_alpha']:.5f}"
              f"  total {r['objective_total']:.5f}")
        print(f"{'':>8}  warp error (cm, median / p90, every 6th view): garment {r['warp_garment_median_cm']:.1f} /"
              f" {r['warp_garment_p90_cm']:.1f}  body {r['warp_body_median_cm']:.1f} / {r['warp_body_p90_cm']:.1f}")
        if "frontier" in r:
            print_frontier(r["frontier"], " " * 10)
