"""The distillation's coverage-precision frontier on one trained 4D NeRF (synthetic subjects).

`smaga experiment distill [--grid RULE=V1,V2 ...] [--threads T] [--json] [overrides ...]` reads the subject's
committed nerf4d checkpoint. `smaga distill` turns the NeRF into Gaussians through rules with shares: the density
threshold, carving's and the interior's shares of the views, the silhouette test's share of the votes. Each setting
of them is one (coverage, precision) point of the PGI bar. This experiment gathers the rules' inputs once
(`smaga.distill.gather`), applies every combination of the given settings to them exactly as the stage does
(clustering included), and scores each against the ground truth at the canonical frame. The frontier (the
settings no other one beats on both figures) says whether any distillation of this model meets the bar, or
whether the model itself is the limit. `smaga experiment pgi --frontier` runs it on the model trained through the
ground-truth deformation. Nothing is written. See docs/experiments/pgi-distill-frontier.md.
"""

from __future__ import annotations

import argparse
import itertools
from dataclasses import dataclass, field, replace

import numpy as np
import torch

from smaga.config import SmagaConfig
from smaga.distill import (clothed_surface, clusters, coverage, gather, precision, select, silhouette_of,
                           training_rays, warp_of)
from smaga.distill.config import DistillConfig
from smaga.errors import SmagaError
from smaga.io.subject import PreparedSubject
from smaga.nerf4d import CHECKPOINT, Grid, NeRF4D, load_checkpoint, load_views
from smaga.presets import PGI_AT_LEAST

# the rules a sweep may vary (distill's config fields) and the default grid around the stage's defaults
RULES = ("threshold", "carve_fraction", "hidden_fraction", "silhouette_fraction")
GRID = {"carve_fraction": [0.5, 0.7, 0.9, 1.0], "hidden_fraction": [0.0, 0.7, 0.8, 0.9],
        "silhouette_fraction": [0.0, 0.8, 0.9, 0.95]}
GRID_HELP = ("values of one of distill's rules to sweep (repeatable; replaces that rule's default values): "
             + ", ".join(RULES))


@dataclass
class Config:
    """The experiment's own options (its flags); the pipeline's config comes from the trailing overrides."""

    grid: list[str] = field(default_factory=list)  # RULE=V1,V2 specs over GRID (`parse_grid`)
    threads: int = 2  # torch intra-op threads
    json: bool = False  # print one JSON object instead of a table
    overrides: list[str] = field(default_factory=list)  # pipeline overrides, e.g. paths.root=DIR subject=dress


def parse_grid(specs: list[str]) -> dict[str, list[float]]:
    """["rule=v1,v2", ...] -> {rule: [v1, v2]} over GRID's rules, each overridden or added by a spec."""
    grid = {k: list(v) for k, v in GRID.items()}
    for spec in specs:
        key, sep, values = spec.partition("=")
        if not sep or key not in RULES:
            raise SmagaError(f"experiment distill: --grid {spec!r}: expected RULE=V1,V2,... with RULE one of "
                             f"{', '.join(RULES)}")
        try:
            grid[key] = [float(v) for v in values.split(",") if v]
        except ValueError:
            raise SmagaError(f"experiment distill: --grid {spec!r}: the values are not numbers") from None
        if not grid[key]:
            raise SmagaError(f"experiment distill: --grid {spec!r}: no values")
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
        raise SmagaError(f"{subject.root / 'gt'}: experiment distill needs a synthetic subject's ground truth")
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


def print_frontier(res: dict, indent: str = "") -> None:
    """A sweep's default and its frontier rows, one line each."""
    def line(r: dict) -> str:
        return (f"coverage {r['coverage']:.3f}  precision {r['precision']:.3f}  ({r['n_gaussians']} Gaussians)"
                + ("  meets the bar" if r["meets_bar"] else ""))

    rows = res["rows"]
    print(f"{indent}distill's defaults: {line(res['default'])}")
    print(f"{indent}frontier of {len(rows)} settings ({sum(r['meets_bar'] for r in rows)} meet the bar):")
    keys = [k for k in rows[0] if k not in ("coverage", "precision", "n_gaussians", "meets_bar", "frontier")]
    for r in sorted((r for r in rows if r["frontier"]), key=lambda r: r["coverage"]):
        print(f"{indent}  " + " ".join(f"{k} {r[k]:g}" for k in keys) + f": {line(r)}")


def parse_args(argv: list[str]) -> Config:
    p = argparse.ArgumentParser(prog="smaga experiment distill", description="the distillation's coverage-precision "
                                "frontier on a trained 4D NeRF (synthetic subjects): every combination of distill's "
                                "shares, scored against the ground truth")
    p.add_argument("--threads", type=int, default=Config.threads, help="torch intra-op threads")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--grid", action="append", default=[], metavar="RULE=V1,V2", help=GRID_HELP)
    p.add_argument("overrides", nargs="*", help="config overrides, e.g. paths.root=DIR subject=skirt_long")
    a = p.parse_args(argv)
    return Config(grid=list(a.grid), threads=a.threads, json=a.json, overrides=list(a.overrides))


def main(argv: list[str]) -> None:
    from smaga.experiments.cli import pipeline_config, print_json

    exp = parse_args(argv)
    grid = parse_grid(exp.grid)
    cfg = pipeline_config("distill", exp.overrides, exp.threads)
    res = run(cfg, grid)
    if exp.json:
        return print_json(res)
    print(f"{cfg.subject.name}: distill's rules on the committed 4D NeRF, PGI figures at the canonical frame")
    print_frontier(res)
