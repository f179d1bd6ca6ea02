"""The distillation's coverage-precision frontier on one trained 4D NeRF (`smaga bench distill`, synthetic subjects).

`smaga distill` turns the NeRF into Gaussians through rules with shares: the density threshold, carving's and the
interior's shares of the views, the silhouette test's share of the votes, the shell. Each setting of them is one
(coverage, precision) point of the PGI bar. This bench gathers the rules' inputs once (`smaga.distill.evidence`),
applies every combination of the given settings to them exactly as the stage does (clustering included), and
scores each against the ground truth at the canonical frame. The frontier (the settings no other one beats on both
figures) says whether any distillation of this model meets the bar, or whether the model itself is the limit.
`smaga bench pgi --frontier` runs it on the model trained through the ground-truth deformation. Nothing is
written. See docs/pgi.md ("The distillation's frontier").
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import torch

from smaga.config import SmagaConfig
from smaga.distill.config import DistillConfig
from smaga.distill.depth import warp_of
from smaga.distill.evidence import gather, select
from smaga.distill.stage import clothed_surface, clusters, silhouette_of, training_rays
from smaga.distill.surface import coverage, precision
from smaga.errors import SmagaError
from smaga.io.subject import PreparedSubject
from smaga.nerf4d.hull import Grid
from smaga.nerf4d.model import CHECKPOINT, NeRF4D, load_checkpoint
from smaga.nerf4d.train import load_views
from smaga.presets.tables import PGI_AT_LEAST

# the rules a sweep may vary (distill's config fields) and the default grid around the stage's defaults
RULES = ("threshold", "shell", "carve_fraction", "hidden_fraction", "silhouette_fraction")
GRID = {"carve_fraction": [0.5, 0.7, 0.9, 1.0], "hidden_fraction": [0.0, 0.7, 0.8, 0.9],
        "silhouette_fraction": [0.0, 0.8, 0.9, 0.95]}


def parse_grid(specs: list[str]) -> dict[str, list[float]]:
    """["rule=v1,v2", ...] -> {rule: [v1, v2]} over GRID's rules, each overridden or added by a spec."""
    grid = {k: list(v) for k, v in GRID.items()}
    for spec in specs:
        key, sep, values = spec.partition("=")
        if not sep or key not in RULES:
            raise SmagaError(f"bench distill: --grid {spec!r}: expected RULE=V1,V2,... with RULE one of "
                             f"{', '.join(RULES)}")
        try:
            grid[key] = [float(v) for v in values.split(",") if v]
        except ValueError:
            raise SmagaError(f"bench distill: --grid {spec!r}: the values are not numbers") from None
        if not grid[key]:
            raise SmagaError(f"bench distill: --grid {spec!r}: no values")
    return grid


def combinations(c: DistillConfig, grid: dict[str, list[float]]) -> tuple[list[dict], list[DistillConfig]]:
    """Every combination of `grid`'s settings, and c with each applied; raises SmagaError naming a field out of
    its domain (checked before any model is trained or gathered)."""
    settings = [dict(zip(grid, values)) for values in itertools.product(*grid.values())]
    configs = [replace(c, **s) for s in settings]
    for ci in [c, *configs]:
        ci.check()
    return settings, configs


def frontier(rows: list[dict]) -> list[bool]:
    """Whether each row {coverage, precision} is Pareto-optimal: no other row is as good on both figures and
    better on one."""
    cov = np.array([r["coverage"] for r in rows])
    prec = np.array([r["precision"] for r in rows])
    beaten = ((cov[None] >= cov[:, None]) & (prec[None] >= prec[:, None])
              & ((cov[None] > cov[:, None]) | (prec[None] > prec[:, None])))
    return (~beaten.any(1)).tolist()


def sweep(cfg: SmagaConfig, model: NeRF4D, hull: Grid, hull_occ: torch.Tensor, meta: dict, subject: PreparedSubject,
          grid: dict[str, list[float]]) -> dict:
    """{"default": the stage's own settings' figures, "rows": one per combination of `grid`'s settings (the
    others at cfg.distill's), each {settings, coverage, precision, n_gaussians, frontier, meets_bar}}."""
    if not subject.has_gt():
        raise SmagaError(f"{subject.root / 'gt'}: bench distill needs a synthetic subject's ground truth")
    c = cfg.distill
    settings, configs = combinations(c, grid)
    frame = int(meta["frames"][0])
    warp = warp_of(subject, meta)
    views = load_views(subject, warp, list(meta["cameras"]))
    rays = training_rays(c, model, warp, views, hull, hull_occ)
    floor = min(ci.threshold for ci in [c, *configs])
    ev = gather(model, hull, hull_occ, c, cfg.device, rays, silhouette_of(c, warp, views), floor)
    garment, surface = clothed_surface(subject, frame, cfg.seed)

    def score(ci) -> dict:
        keep, _ = select(ev, ci)
        means = (clusters(ev.x[keep].numpy().astype(np.float64), ev.density[keep].numpy().astype(np.float64),
                          ci.n_gaussians, ev.grid)[1] if keep.any() else np.zeros((0, 3)))
        cov, prec = coverage(garment, means, c.eval_radius), precision(means, surface, c.eval_radius)
        return {"coverage": cov, "precision": prec, "n_gaussians": len(means),
                "meets_bar": bool(cov >= PGI_AT_LEAST["coverage"] and prec >= PGI_AT_LEAST["precision"])}

    rows = [s | score(ci) for s, ci in zip(settings, configs)]
    for row, best in zip(rows, frontier(rows)):
        row["frontier"] = best
    return {"default": score(c), "rows": rows}


def run(cfg: SmagaConfig, grid: dict[str, list[float]]) -> dict:
    """`sweep` on `cfg.subject`'s committed 4D NeRF checkpoint."""
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    model, hull, hull_occ, meta = load_checkpoint(cfg.paths.models("nerf4d", subject.name) / CHECKPOINT)
    return sweep(cfg, model, hull, hull_occ, meta, subject, grid)
