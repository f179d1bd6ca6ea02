"""How well a trained 4D NeRF's warp explains the ground-truth motion (synthetic subjects).

`smaga experiment warp [--stride S] [--iterations I] [--threads T] [--json] [overrides ...]` reads the subject's
committed nerf4d checkpoint. Every `stride`-th training view's ground-truth vertices (garment and body, the same
vertex at every frame) are carried into canonical space as the NeRF carries its samples (skeleton, then skeleton +
the learned residual) and compared with the same vertices at the canonical frame. A third row fits a fresh
residual of the checkpoint's own form (`deform_res`, its time slices) directly to the ground truth on the other
training views, with the nerf4d's offset smoothness weights, and scores it on the held-out ones: what the residual
could carry if the images taught it the swing. See docs/experiments/pgi-residual-capacity.md.
"""

from __future__ import annotations

import argparse
import copy
from dataclasses import dataclass, field

import numpy as np
import torch

from smaga.config import SmagaConfig
from smaga.distill import warp_of
from smaga.errors import SmagaError
from smaga.io.subject import PreparedSubject
from smaga.nerf4d import CHECKPOINT, NeRF4D, SkeletonWarp, Views, load_checkpoint, load_views

PARTS = ("garment", "body")
MAX_VERTICES = 1500  # per part, evenly strided: the figures are medians, and the fit stays seconds


@dataclass
class Config:
    """The experiment's own options (its flags); the pipeline's config comes from the trailing overrides."""

    stride: int = 6  # every k-th training view is scored (and held out of the fit)
    iterations: int = 600  # Adam steps of the residual fitted to the truth
    lr: float = 0.02  # the fit's learning rate (times the residual's; not a flag)
    threads: int = 2  # torch intra-op threads
    json: bool = False  # print one JSON object instead of a table
    overrides: list[str] = field(default_factory=list)  # pipeline overrides, e.g. paths.root=DIR subject=dress

    def check(self) -> None:
        if self.stride <= 0 or self.iterations <= 0:
            raise SmagaError("experiment warp: --stride and --iterations must be positive")


@dataclass
class Carried:
    """Ground-truth vertices of some views carried as the NeRF carries its samples; all [m, 3] but times [m]."""

    x_sk: torch.Tensor  # skeleton-canonical positions
    offset: torch.Tensor  # the learned residual there
    times: torch.Tensor  # warp times (long)
    target: torch.Tensor  # the residual that would put them on their canonical-frame position


@torch.no_grad()
def carry(model: NeRF4D, warp: SkeletonWarp, views: Views, verts: np.ndarray, frames: list[int],
          vs: list[int]) -> Carried:
    """Vertices verts [T, n, 3] (indexed by global frame; warp frames `frames`) of views vs -> `Carried`."""
    device = warp.joints.device
    canon = torch.as_tensor(np.asarray(verts[frames[0]]), dtype=torch.float32, device=device)
    parts = []
    for v in vs:
        t = int(views.times[v])
        x = torch.as_tensor(np.asarray(verts[frames[t]]), dtype=torch.float32, device=device)
        x_sk = warp.canonicalise(x[None], torch.tensor([t]))[0]
        ts = torch.full((len(x),), t, dtype=torch.long, device=device)
        parts.append((x_sk, model.offset(x_sk, ts), ts, canon - x_sk))
    return Carried(*(torch.cat([p[i] for p in parts]) for i in range(4)))


def fit_residual(model: NeRF4D, x_sk: torch.Tensor, times: torch.Tensor, target: torch.Tensor, w_tv: float,
                 w_time: float, iterations: int, lr: float) -> NeRF4D:
    """A copy of `model` whose offset volume, from zero, is fitted to `target` offsets [m, 3] at skeleton-
    canonical points x_sk [m, 3] (warp times [m]), with the offsets' smoothness terms."""
    fitted = copy.deepcopy(model)
    with torch.no_grad():
        fitted.deform.volume.zero_()
    opt = torch.optim.Adam(fitted.deform.parameters(), lr=lr, eps=1e-15)
    for _ in range(iterations):
        off = fitted.offset(x_sk, times)
        loss = ((off - target).pow(2).sum(-1).mean() + w_tv * fitted.deform.tv()
                + w_time * fitted.deform.time_smoothness())
        opt.zero_grad()
        loss.backward()
        opt.step()
    return fitted.eval()


def vertex_subset(verts: np.ndarray) -> np.ndarray:
    """[T, n, 3] ground-truth vertices -> at most MAX_VERTICES of them, evenly strided, at every frame."""
    pick = np.unique(np.linspace(0, verts.shape[1] - 1, min(MAX_VERTICES, verts.shape[1])).round().astype(int))
    return verts[:, pick]


def error_summary(err: torch.Tensor) -> dict[str, float]:
    """Median and p90 (cm) of distances [m] in metres."""
    return {"median_cm": 100 * float(err.median()), "p90_cm": 100 * float(err.quantile(0.9))}


def run(cfg: SmagaConfig, exp: Config) -> dict[str, dict[str, dict[str, float]]]:
    """{part: {"skeleton" | "residual" | "fitted": {median_cm, p90_cm}}} of `cfg.subject`'s nerf4d checkpoint."""
    exp.check()
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    if not subject.has_gt():
        raise SmagaError(f"{subject.root / 'gt'}: experiment warp needs a synthetic subject's ground truth")
    model, _, _, meta = load_checkpoint(cfg.paths.models("nerf4d", subject.name) / CHECKPOINT)
    warp = warp_of(subject, meta)
    views = load_views(subject, warp, list(meta["cameras"]))
    frames = [int(f) for f in meta["frames"]]
    # view 0 is the canonical frame, the identity by construction; the scored views are held out of the fit
    scored = list(range(1, len(views), exp.stride))
    fitted_on = [v for v in range(1, len(views)) if v not in set(scored)]
    if not fitted_on:
        raise SmagaError(f"experiment warp: --stride {exp.stride} leaves no training view to fit the residual on")
    out: dict[str, dict[str, dict[str, float]]] = {}
    for part in PARTS:
        verts = vertex_subset(subject.gt(f"{part}_vertices"))
        held = carry(model, warp, views, verts, frames, scored)
        fit = carry(model, warp, views, verts, frames, fitted_on)
        fitted = fit_residual(model, fit.x_sk, fit.times, fit.target, cfg.nerf4d.w_deform_tv,
                              cfg.nerf4d.w_deform_time, exp.iterations, exp.lr)
        with torch.no_grad():
            off_fit = fitted.offset(held.x_sk, held.times)
        out[part] = {
            "skeleton": error_summary(held.target.norm(dim=-1)),
            "residual": error_summary((held.target - held.offset).norm(dim=-1)),
            "fitted": error_summary((held.target - off_fit).norm(dim=-1)),
        }
    return out


def parse_args(argv: list[str]) -> Config:
    p = argparse.ArgumentParser(prog="smaga experiment warp", description="a trained 4D NeRF's warp against the "
                                "ground-truth motion (synthetic subjects)")
    p.add_argument("--stride", type=int, default=Config.stride, help="every k-th training view is scored")
    p.add_argument("--iterations", type=int, default=Config.iterations,
                   help="Adam steps of the residual fitted to the truth")
    p.add_argument("--threads", type=int, default=Config.threads, help="torch intra-op threads")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("overrides", nargs="*", help="config overrides, e.g. paths.root=DIR subject=skirt_long")
    a = p.parse_args(argv)
    return Config(stride=a.stride, iterations=a.iterations, threads=a.threads, json=a.json,
                  overrides=list(a.overrides))


def main(argv: list[str]) -> None:
    from smaga.experiments.cli import pipeline_config, print_json

    exp = parse_args(argv)
    exp.check()
    cfg = pipeline_config("warp", exp.overrides, exp.threads)
    torch.manual_seed(0)
    res = run(cfg, exp)
    if exp.json:
        return print_json(res)
    print(f"{cfg.subject.name}: ground-truth vertices carried to the canonical frame, distance to their canonical "
          "position (cm), median / p90")
    for part, rows in res.items():
        cells = "  ".join(f"{k} {r['median_cm']:5.1f} / {r['p90_cm']:5.1f}" for k, r in rows.items())
        print(f"{part:>8}: {cells}")
