"""Training of the 4D NeRF: what it starts from (`setup`: the skeleton warp, the training views, the carved hull
and an untrained model), the ray batches, and the optimisation loop (`train`)."""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch
from tqdm import tqdm

from smaga.errors import SmagaError
from smaga.runtime import stop_unless_finite
from smaga.io.subject import PreparedSubject
from smaga.nerf4d.config import NeRF4DConfig
from smaga.nerf4d.hull import Grid, build_hull
from smaga.nerf4d.model import FieldSpec, NeRF4D, render_rays
from smaga.nerf4d.objective import losses
from smaga.nerf4d.views import Views, gather_rays, heading_weights, load_views, ray_pools, view_headings, view_ranges
from smaga.nerf4d.warp import SkeletonWarp

if TYPE_CHECKING:
    from smaga.config import SmagaConfig


def field_spec(c: NeRF4DConfig) -> FieldSpec:
    """The networks' sizes of a nerf4d config."""
    return FieldSpec(list(c.plane_res), c.features, c.hidden, c.time_res, c.deform_res)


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
    """Seed, warp, views, hull and an untrained model for `subject`'s `train` split (the stage's start, and the
    PGI experiment's for each of its rows)."""
    c = cfg.nerf4d
    split = subject.splits().get("train")
    if split is None or not split.frames:
        raise SmagaError(f"{subject.root / 'splits.json'}: no `train` split with frames")
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    start = time.perf_counter()
    warp = SkeletonWarp(subject.poses(), split.frames, c.skin_k, c.skin_sigma)
    views = load_views(subject, warp, split.cameras)
    grid, occ = build_hull(warp, views, c)
    near, far = view_ranges(warp, views, grid, occ)
    t_hull = time.perf_counter() - start
    box_lo = grid.lo
    box_hi = grid.lo + np.asarray(grid.shape) * grid.voxel
    # the hull and depth ranges are one-off CPU work; training and evaluation run on cfg.device
    device = torch.device(cfg.device)
    model = NeRF4D(field_spec(c), box_lo, box_hi, warp.n_views)
    return Setup(warp.to(device), views.to(device), grid, occ.to(device), near.to(device), far.to(device),
                 model.to(device), split.cameras, t_hull)


def provenance(cfg: SmagaConfig, subject: PreparedSubject, s: Setup) -> dict:
    """The checkpoint's `meta`: what distill needs to rebuild the warp and the views, and the config it came from."""
    c = cfg.nerf4d
    return {"subject": subject.name, "frames": s.warp.frames, "cameras": s.cameras,
            "skin_k": c.skin_k, "skin_sigma": c.skin_sigma, "seed": cfg.seed, "config": asdict(c)}


def view_weights(warp: SkeletonWarp, views: Views, cfg: NeRF4DConfig) -> torch.Tensor | None:
    """[V] the views' drawing weights balanced by heading (`heading_weights`), or None: drawn uniformly."""
    if cfg.heading_balance <= 0:
        return None
    return heading_weights(view_headings(warp, views), cfg.heading_bins, cfg.heading_balance)


def sample_rays(fg, bg, cfg: NeRF4DConfig, gen: torch.Generator,
                weights: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """views [Vb] and pixel indices [Vb, R]: (1 - bg_fraction) foreground rays, the rest background.
    fg, bg: `ray_pools`. weights: [V] the views' drawing weights (`view_weights`; without replacement); None
    draws them uniformly."""
    usable = torch.as_tensor([v for v in range(len(fg)) if len(fg[v]) + len(bg[v]) > 0])
    Vb = min(cfg.views_per_batch, len(usable))
    if weights is None:
        views = usable[torch.randperm(len(usable), generator=gen)[:Vb]]
    else:
        views = usable[torch.multinomial(weights[usable], Vb, replacement=False, generator=gen)]
    R = max(cfg.rays // Vb, 1)
    pix = []
    for v in views.tolist():
        n_bg = R if len(fg[v]) == 0 else (0 if len(bg[v]) == 0 else int(round(R * cfg.bg_fraction)))
        parts = [pool[torch.randint(len(pool), (n,), generator=gen)] for pool, n in ((fg[v], R - n_bg), (bg[v], n_bg)) if n]
        pix.append(torch.cat(parts))
    return views, torch.stack(pix)


def lr_factor(cfg: NeRF4DConfig, frac: float) -> float:
    """The learning rate's share of cfg.lr at `frac` of training: cosine decay to cfg.lr_final_ratio."""
    return cfg.lr_final_ratio + (1 - cfg.lr_final_ratio) * 0.5 * (1 + math.cos(math.pi * frac))


def render_batch(model: NeRF4D, warp: SkeletonWarp, views: Views, grid: Grid, occ: torch.Tensor, near: torch.Tensor,
                 far: torch.Tensor, vids: torch.Tensor, pix: torch.Tensor, cfg: NeRF4DConfig,
                 gen: torch.Generator) -> tuple[dict, torch.Tensor, torch.Tensor]:
    """The drawn rays (views vids [Vb], pixels pix [Vb, R]) rendered with jittered samples: `render_rays`' output
    and the targets rgb [Vb, R, 3], mask [Vb, R]."""
    o, d, n, f, rgb, mask = gather_rays(views, vids, pix, near, far)
    out = render_rays(model, warp, grid, occ, o, d, n, f, views.times[vids.to(views.times.device)], cfg.samples,
                      generator=gen)
    return out, rgb, mask


def logged(terms: dict[str, torch.Tensor], out: dict, rgb: torch.Tensor) -> dict[str, float]:
    """A step's loss terms as floats, and the batch's PSNR (dB)."""
    last = {k: float(v.detach()) for k, v in terms.items()}
    last["psnr"] = -10 * math.log10(max(float((out["rgb"] - rgb).detach().pow(2).mean()), 1e-10))
    return last


def train(model: NeRF4D, warp: SkeletonWarp, views: Views, grid: Grid, occ: torch.Tensor, near: torch.Tensor,
          far: torch.Tensor, cfg: NeRF4DConfig, seed: int, live=None) -> dict[str, float]:
    """Optimise the model in place (docs/pgi.md, "The 4D NeRF"); returns the last logged losses (`logged`).

    Each iteration draws `views_per_batch` views (balanced by heading) and their rays from the hull-covered
    pixels, renders them with jittered samples, and takes one Adam step on the objective (`losses`) at a
    cosine-decayed learning rate. Every draw comes from one generator seeded with `seed`."""
    fg, bg = ray_pools(views, near, far)
    if not any(len(f) for f in fg):
        raise SmagaError("nerf4d: no foreground pixel of any training frame lies inside the visual hull")
    weights = view_weights(warp, views, cfg)
    gen = torch.Generator().manual_seed(seed)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, eps=1e-15)
    last: dict[str, float] = {}
    bar = tqdm(range(cfg.iterations), desc="nerf4d", unit="it", mininterval=2.0)
    for it in bar:
        frac = it / max(cfg.iterations - 1, 1)
        for g in opt.param_groups:
            g["lr"] = cfg.lr * lr_factor(cfg, frac)
        vids, pix = sample_rays(fg, bg, cfg, gen, weights)
        out, rgb, mask = render_batch(model, warp, views, grid, occ, near, far, vids, pix, cfg, gen)
        terms = losses(model, out, rgb, mask, cfg, frac)
        stop_unless_finite("nerf4d", it, loss=terms["total"].detach())
        opt.zero_grad(set_to_none=True)
        terms["total"].backward()
        opt.step()
        if it % cfg.log_every == 0 or it == cfg.iterations - 1:
            last = logged(terms, out, rgb)
            bar.set_postfix(loss=f"{last['total']:.4f}", psnr=f"{last['psnr']:.1f}")
            if live is not None:
                for k, v in last.items():
                    live.log_metric(f"train/{k}", v)
                live.next_step()
    return last
