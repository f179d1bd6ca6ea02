"""How well a trained 4D NeRF's warp explains the ground-truth motion (`smaga bench warp`, synthetic subjects).

Every `stride`-th training view's ground-truth vertices (garment and body, the same vertex at every frame) are
carried into canonical space as the NeRF carries its samples (skeleton, then skeleton + the learned residual)
and compared with the same vertices at the canonical frame. A third row fits a fresh residual of the
checkpoint's own form (`deform_res`; time slices, free or across-view, or motion features) directly to the
ground truth on the other training views, with the nerf4d's offset smoothness weights, and scores it on the
held-out ones: what the residual could carry if the images taught it the swing. See docs/pgi.md ("What the
residual learns").
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch

from smaga.config import SmagaConfig
from smaga.distill.depth import warp_of
from smaga.errors import SmagaError
from smaga.io.subject import PreparedSubject
from smaga.nerf4d.model import CHECKPOINT, NeRF4D, load_checkpoint
from smaga.nerf4d.train import Views, load_views
from smaga.nerf4d.warp import SkeletonWarp

PARTS = ("garment", "body")
MAX_VERTICES = 1500  # per part, evenly strided: the figures are medians, and the fit stays seconds


@dataclass
class Carried:
    """Ground-truth vertices of some views carried as the NeRF carries its samples; all [m, 3] but times [m]."""

    x_sk: torch.Tensor  # skeleton-canonical positions
    offset: torch.Tensor  # the learned residual there
    eye_sk: torch.Tensor  # each vertex's view's camera centre carried by its blend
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
        x_sk, eye_sk = (a[0] for a in warp.canonicalise(x[None], torch.tensor([t]), views.origins[v][None].to(device)))
        ts = torch.full((len(x),), t, dtype=torch.long, device=device)
        # a free residual ignores the eye, an across-view one needs it: always passed
        parts.append((x_sk, model.offset(x_sk, ts, eye_sk), eye_sk, ts, canon - x_sk))
    return Carried(*(torch.cat([p[i] for p in parts]) for i in range(5)))


def fit_residual(model: NeRF4D, x_sk: torch.Tensor, eye_sk: torch.Tensor, times: torch.Tensor,
                 target: torch.Tensor, w_tv: float, w_time: float, iterations: int, lr: float) -> NeRF4D:
    """A copy of `model` whose offset volume, from zero, is fitted to `target` offsets [m, 3] at skeleton-
    canonical points x_sk [m, 3] (carried eyes eye_sk, warp times [m]), with the offsets' smoothness terms."""
    fitted = copy.deepcopy(model)
    with torch.no_grad():
        fitted.deform.volume.zero_()
    opt = torch.optim.Adam(fitted.deform.parameters(), lr=lr * fitted.deform.lr_scale, eps=1e-15)
    for _ in range(iterations):
        off = fitted.offset(x_sk, times, eye_sk)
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


def run(cfg: SmagaConfig, stride: int, iterations: int, lr: float = 0.02) -> dict[str, dict[str, dict[str, float]]]:
    """{part: {"skeleton" | "residual" | "fitted": {median_cm, p90_cm}}} of `cfg.subject`'s nerf4d checkpoint."""
    if stride <= 0 or iterations <= 0:
        raise SmagaError("bench warp: --stride and --iterations must be positive")
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    if not subject.has_gt():
        raise SmagaError(f"{subject.root / 'gt'}: bench warp needs a synthetic subject's ground truth")
    model, _, _, meta = load_checkpoint(cfg.paths.models("nerf4d", subject.name) / CHECKPOINT)
    warp = warp_of(subject, meta)
    views = load_views(subject, warp, list(meta["cameras"]))
    frames = [int(f) for f in meta["frames"]]
    # view 0 is the canonical frame, the identity by construction; the scored views are held out of the fit
    scored = list(range(1, len(views), stride))
    fitted_on = [v for v in range(1, len(views)) if v not in set(scored)]
    if not fitted_on:
        raise SmagaError(f"bench warp: --stride {stride} leaves no training view to fit the residual on")
    out: dict[str, dict[str, dict[str, float]]] = {}
    for part in PARTS:
        verts = vertex_subset(subject.gt(f"{part}_vertices"))
        held = carry(model, warp, views, verts, frames, scored)
        fit = carry(model, warp, views, verts, frames, fitted_on)
        fitted = fit_residual(model, fit.x_sk, fit.eye_sk, fit.times, fit.target, cfg.nerf4d.w_deform_tv,
                              cfg.nerf4d.w_deform_time, iterations, lr)
        with torch.no_grad():
            off_fit = fitted.offset(held.x_sk, held.times, held.eye_sk)
        out[part] = {
            "skeleton": error_summary(held.target.norm(dim=-1)),
            "residual": error_summary((held.target - held.offset).norm(dim=-1)),
            "fitted": error_summary((held.target - off_fit).norm(dim=-1)),
        }
    return out
