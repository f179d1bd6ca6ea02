"""Training data, the visual hull, ray batches, losses and the optimisation loop of the 4D NeRF."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from scipy import ndimage
from tqdm import tqdm

from smaga.body.bone_weights import bone_distances
from smaga.errors import SmagaError
from smaga.io.subject import Camera, PreparedSubject
from smaga.nerf4d.config import NeRF4DConfig
from smaga.nerf4d.hull import Grid, carve, depth_ranges
from smaga.nerf4d.model import NeRF4D, render_rays
from smaga.nerf4d.prune import refine_occupancy
from smaga.nerf4d.warp import SkeletonWarp

_GROUND_SLACK = 0.05  # metres below z = 0 kept in the canonical box (feet, anti-aliased soles)


@dataclass
class Views:
    """The training views: one (camera, frame) pair each; `times` index the warp's frames."""

    cams: list[Camera]  # [V]
    times: torch.Tensor  # [V] long
    rgb: torch.Tensor  # [V, H, W, 3] sRGB in [0, 1]
    mask: torch.Tensor  # [V, H, W] in [0, 1]
    origins: torch.Tensor  # [V, 3] camera centres
    dirs: torch.Tensor  # [V, H*W, 3] pixel rays with camera z = 1 (depth parametrisation)

    def __len__(self) -> int:
        return len(self.cams)

    def to(self, device: torch.device) -> "Views":
        """A copy with every tensor on `device` (the cameras stay numpy)."""
        return Views(self.cams, self.times.to(device), self.rgb.to(device), self.mask.to(device),
                     self.origins.to(device), self.dirs.to(device))


def pixel_dirs(cam: Camera) -> tuple[torch.Tensor, torch.Tensor]:
    """Camera centre [3] and world ray directions [H*W, 3] with unit camera depth, pixel centres at +0.5."""
    v, u = np.mgrid[0 : cam.height, 0 : cam.width] + 0.5
    pix = np.stack([u, v, np.ones_like(u)], -1).reshape(-1, 3) @ np.linalg.inv(cam.K).T
    R, t = cam.w2c[:3, :3], cam.w2c[:3, 3]
    return torch.as_tensor(-R.T @ t, dtype=torch.float32), torch.as_tensor(pix @ R, dtype=torch.float32)


def pixel_steps(cam: Camera) -> torch.Tensor:
    """[2, 3] change of `pixel_dirs`' world direction per pixel along u and along v (camera depth unchanged)."""
    return torch.as_tensor(np.linalg.inv(cam.K)[:, :2].T @ cam.w2c[:3, :3], dtype=torch.float32)


def jitter_dirs(d: torch.Tensor, steps: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    """Directions [Vb, R, 3] moved to a uniform random point of their pixel; steps [Vb, 2, 3] from `pixel_steps`."""
    j = (torch.rand(*d.shape[:2], 2, generator=gen) - 0.5).to(d)
    return d + j[..., :1] * steps[:, None, 0] + j[..., 1:] * steps[:, None, 1]


def load_views(subject: PreparedSubject, warp: SkeletonWarp, cameras: list[str]) -> Views:
    """Every (camera, frame) of the training split, frames in the warp's order."""
    all_cams = subject.cameras()
    missing = [c for c in cameras if c not in all_cams]
    if missing:
        raise SmagaError(f"{subject.root / 'cameras.json'}: training cameras {missing} not defined")
    cams, times, rgb, mask, origins, dirs = [], [], [], [], [], []
    for cam in cameras:
        o, d = pixel_dirs(all_cams[cam])
        for i, t in enumerate(warp.frames):
            cams.append(all_cams[cam])
            times.append(i)
            rgb.append(subject.frame(cam, t))
            m = subject.mask(cam, t)
            if m.shape != rgb[-1].shape[:2]:
                raise SmagaError(f"{subject.root}/masks/{cam}/{t:05d}.png: size {m.shape} != frame {rgb[-1].shape[:2]}")
            mask.append(m)
            origins.append(o)
            dirs.append(d)
    if len({r.shape for r in rgb}) != 1:
        raise SmagaError(f"{subject.root}/frames: training frames differ in size ({sorted({r.shape for r in rgb})})")
    return Views(cams, torch.as_tensor(times), torch.as_tensor(np.stack(rgb)), torch.as_tensor(np.stack(mask)),
                 torch.stack(origins), torch.stack(dirs))


def build_hull(warp: SkeletonWarp, views: Views, cfg: NeRF4DConfig) -> tuple[Grid, torch.Tensor]:
    """Canonical box around the canonical skeleton, carved by the masks; returns the grid and [X, Y, Z] bool."""
    j = warp.joints_c.numpy().astype(np.float64)
    lo, hi = j.min(0) - cfg.bbox_margin, j.max(0) + cfg.bbox_margin
    lo[2] = max(lo[2], -_GROUND_SLACK)
    grid = Grid.around(lo, hi, cfg.hull_resolution)
    x = grid.centres()
    w = warp.canonical_weights(x)
    occ = carve(lambda v: warp.forward(x, int(views.times[v]), w), views.cams, views.mask.numpy(),
                cfg.hull_min_fraction, cfg.hull_dilate_px, cfg.hull_mask_threshold)
    # one voxel of slack so nearest-voxel lookups never clip a surface lying on the hull's boundary
    occ = ndimage.binary_dilation(occ.reshape(grid.shape).numpy(), iterations=1)
    if not occ.any():
        raise SmagaError("nerf4d: the visual hull is empty (masks and skeleton disagree: check poses.npz and masks)")
    return grid, torch.as_tensor(occ)


def view_ranges(warp: SkeletonWarp, views: Views, grid: Grid, occ: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """near, far [V, H*W] depth range of the hull in every view (near > far where the hull is absent)."""
    x = grid.centres()[occ.flatten().cpu()].to(warp.joints_c.device)
    w = warp.canonical_weights(x)
    near, far = depth_ranges(lambda v: warp.forward(x, int(views.times[v]), w), views.cams,
                             radius=grid.voxel * math.sqrt(3) / 2)
    return near.flatten(1), far.flatten(1)


def ray_pools(views: Views, near: torch.Tensor, far: torch.Tensor) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """Per view: foreground pixels and background pixels that the hull covers (the only rays that matter)."""
    valid = (near < far).cpu()
    m = views.mask.flatten(1).cpu()
    fg = [torch.nonzero(valid[v] & (m[v] >= 0.5)).flatten() for v in range(len(views))]
    bg = [torch.nonzero(valid[v] & (m[v] < 0.5)).flatten() for v in range(len(views))]
    return fg, bg


def time_window(cfg: NeRF4DConfig, frac: float, n_times: int) -> int:
    """The last warp time training may draw views from at `frac` of training: all of them, or with
    cfg.progressive_until > 0, a window from the canonical frame that grows linearly from
    cfg.progressive_window of the frames to all of them by that fraction of training."""
    if cfg.progressive_until <= 0:
        return n_times - 1
    share = cfg.progressive_window + (1 - cfg.progressive_window) * min(frac / cfg.progressive_until, 1.0)
    return max(int(round(share * (n_times - 1))), 1)


def carry_slices(model: NeRF4D, window: int, admitted: int) -> int:
    """Warm-start the residual's time slices that the window up to view `window` newly reaches from the last one
    admitted before (`OffsetVolume.carry_forward`); returns the last slice admitted now."""
    last = model.deform.last_slice(float(model.time_coord(torch.tensor(window))))
    if last > admitted:
        model.deform.carry_forward(admitted, last)
    return max(last, admitted)


def view_headings(warp: SkeletonWarp, views: Views) -> torch.Tensor:
    """[V] azimuth (radians, about canonical +Z) of each view's optical axis in the canonical body frame: the
    camera's forward direction carried back by the inverse of the root's canonical -> frame rotation."""
    fwd = torch.as_tensor(np.stack([c.w2c[2, :3] for c in views.cams]), dtype=torch.float32)  # [V, 3] world
    R = warp.M[views.times.cpu(), warp.root, :3, :3].cpu()  # [V, 3, 3] canonical -> frame
    d = torch.einsum("vji,vj->vi", R, fwd)  # R^T fwd
    return torch.atan2(d[:, 0], d[:, 1])


def heading_weights(headings: torch.Tensor, bins: int, balance: float) -> torch.Tensor:
    """[V] drawing weights count^-balance, count = how many views share the view's sector (`bins` equal
    sectors of heading): at balance 1 every occupied sector is drawn equally often."""
    sector = ((headings + math.pi) / (2 * math.pi) * bins).floor().long().clamp(0, bins - 1)
    count = torch.bincount(sector, minlength=bins).float()
    return count[sector].pow(-balance)


def sample_rays(fg, bg, cfg: NeRF4DConfig, gen: torch.Generator, allowed: torch.Tensor | None = None,
                weights: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """views [Vb] and pixel indices [Vb, R]: (1 - bg_fraction) foreground rays, the rest background.
    allowed: [V] bool, the views that may be drawn (all when None). weights: [V] the views' drawing weights
    (`heading_weights`; without replacement); None draws them uniformly."""
    usable = torch.as_tensor([v for v in range(len(fg)) if len(fg[v]) + len(bg[v]) > 0
                              and (allowed is None or bool(allowed[v]))])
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


def gather_rays(views: Views, vids: torch.Tensor, pix: torch.Tensor, near: torch.Tensor, far: torch.Tensor):
    """origins, dirs [Vb, R, 3], near, far [Vb, R], targets rgb [Vb, R, 3] and mask [Vb, R]."""
    vids, pix = vids.to(views.rgb.device), pix.to(views.rgb.device)
    Vb, R = pix.shape
    o = views.origins[vids][:, None].expand(Vb, R, 3)
    d = torch.gather(views.dirs[vids], 1, pix[..., None].expand(Vb, R, 3))
    rgb = torch.gather(views.rgb[vids].flatten(1, 2), 1, pix[..., None].expand(Vb, R, 3))
    mask = torch.gather(views.mask[vids].flatten(1), 1, pix)
    return o, d, torch.gather(near[vids], 1, pix), torch.gather(far[vids], 1, pix), rgb, mask


def binary(opacity: torch.Tensor) -> torch.Tensor:
    """Mean 4 a (1 - a) over sample opacities: 1 for a half-transparent fog sample, 0 for empty or solid ones."""
    return (4.0 * opacity * (1.0 - opacity)).mean() if opacity.numel() else opacity.sum() * 0.0


def eikonal(model: NeRF4D, out: dict, cfg: NeRF4DConfig) -> torch.Tensor:
    """Mean (|grad sdf| - 1)^2 at up to cfg.eikonal_points of the batch's evaluated samples (evenly strided over
    them), at their canonical positions and times; zero for a density field."""
    m = out["x_sk"].shape[0]
    if model.spec.geometry != "sdf" or m == 0 or cfg.eikonal_points <= 0:
        return out["opacity"].sum() * 0.0
    idx = torch.linspace(0, m - 1, min(cfg.eikonal_points, m), device=out["x_sk"].device).long()
    x_c = (out["x_sk"][idx] + out["offset"][idx]).detach()
    g = model.sdf_gradient(x_c, out["view"][idx], cfg.eikonal_eps)
    return (g.norm(dim=-1) - 1.0).pow(2).mean()


def sdf_beta(cfg: NeRF4DConfig, frac: float) -> float:
    """The SDF density's sharpness (metres) at `frac` of training: geometric from sdf_beta_start to sdf_beta_end."""
    return cfg.sdf_beta_start * (cfg.sdf_beta_end / cfg.sdf_beta_start) ** min(max(frac, 0.0), 1.0)


def deform_weights(x_sk: torch.Tensor, warp: SkeletonWarp, cfg: NeRF4DConfig) -> torch.Tensor | None:
    """[m] weight of each sample's squared residual offset by its distance to the nearest canonical bone, or None
    (cfg.deform_body_radius <= 0: the uniform cfg.w_deform)."""
    if cfg.deform_body_radius <= 0:
        return None
    d = bone_distances(x_sk, warp.joints_c, warp.parents).min(1).values
    u = ((d - cfg.deform_body_radius) / max(cfg.deform_release, 1e-6)).clamp(0.0, 1.0)
    return cfg.w_deform + (cfg.w_deform_far - cfg.w_deform) * u * u * (3 - 2 * u)


def losses(model: NeRF4D, out: dict, rgb: torch.Tensor, mask: torch.Tensor, cfg: NeRF4DConfig,
           frac: float = 1.0, deform_weight: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
    """Named loss terms (already weighted) of one batch at `frac` of training; `total` is their sum.

    deform_weight: [m] per-sample weights of the squared offset (`deform_weights`); None: cfg.w_deform."""
    zero = rgb.sum() * 0.0
    w_dist = cfg.w_distortion if frac >= cfg.distortion_start else 0.0
    w_bin = cfg.w_binary if frac >= cfg.binary_start else 0.0
    terms = {
        "rgb": cfg.w_rgb * (out["rgb"] - rgb).pow(2).mean(),
        "alpha": cfg.w_alpha * (out["alpha"] - mask).pow(2).mean(),
        "distortion": w_dist * out["distortion"].mean(),
        "binary": w_bin * binary(out["opacity"]),
        "sparsity": cfg.w_sparsity * out["opacity"].mean() if out["opacity"].numel() else zero,
        "occlusion": cfg.w_occlusion * (out["opacity"] * out["occluded"]).mean() if out["opacity"].numel() else zero,
        "deform": ((cfg.w_deform if deform_weight is None else deform_weight) * out["offset"].pow(2).sum(-1)).mean()
        if out["offset"].numel() else zero,
        "tv": cfg.w_tv * sum(p.tv() for p in model.field.planes()),
        "time_smooth": cfg.w_time_smooth * sum(p.time_smoothness() for p in model.field.planes()),
        "time_l1": cfg.w_time_l1 * sum(p.time_l1() for p in model.field.planes()),
        "deform_tv": cfg.w_deform_tv * model.deform.tv(),
        "deform_time": cfg.w_deform_time * model.deform.time_smoothness(),
        "eikonal": cfg.w_eikonal * eikonal(model, out, cfg) if model.spec.geometry == "sdf" else zero,
    }
    terms["total"] = sum(terms.values())
    return terms


def mean_range(near: torch.Tensor, far: torch.Tensor) -> float:
    """Mean depth range (camera depth units, metres) over the pixels the hull covers."""
    valid = near < far
    return float((far - near)[valid].mean()) if bool(valid.any()) else 0.0


def prune_iterations(cfg: NeRF4DConfig) -> set[int]:
    """The iterations after which the hull is refined (cfg.hull_prune_at: fractions of the run)."""
    return {min(int(round(f * cfg.iterations)), cfg.iterations - 1) for f in cfg.hull_prune_at}


def param_groups(model: NeRF4D, lr: float, deform_lr: float = 1.0, separate: bool = False) -> list[dict]:
    """Adam's parameter groups, each with its `base_lr` for the cosine schedule: the residual's volume learns at
    deform_lr times its module's `lr_scale` of lr (the motion residual's at lr / K), everything else at lr. The
    residual gets a group of its own, the last, when its rate differs or when `separate`."""
    scale = model.deform.lr_scale * deform_lr
    if scale == 1.0 and not separate:
        return [{"params": list(model.parameters()), "lr": lr, "base_lr": lr}]
    deform = set(id(p) for p in model.deform.parameters())
    rest = [p for p in model.parameters() if id(p) not in deform]
    return [{"params": rest, "lr": lr, "base_lr": lr},
            {"params": list(model.deform.parameters()), "lr": lr * scale, "base_lr": lr * scale}]


@dataclass
class Fit:
    """What training leaves: the last logged losses, the (refined) hull and its depth ranges, and a log of the
    refinements."""

    last: dict[str, float]
    occ: torch.Tensor
    near: torch.Tensor
    far: torch.Tensor
    refinements: list[dict[str, float]]


def train(model: NeRF4D, warp: SkeletonWarp, views: Views, grid: Grid, occ: torch.Tensor, near: torch.Tensor,
          far: torch.Tensor, cfg: NeRF4DConfig, seed: int, live=None) -> Fit:
    """Optimise the model in place, refining the hull at `prune_iterations(cfg)` (docs/pgi.md)."""
    if cfg.progressive_until > 1 or not 0 <= cfg.progressive_window <= 1:
        raise SmagaError(f"nerf4d.progressive_until={cfg.progressive_until}, progressive_window="
                         f"{cfg.progressive_window}: expected shares of training and of the frames, at most 1")
    if cfg.heading_balance < 0 or cfg.heading_bins < 1:
        raise SmagaError(f"nerf4d.heading_balance={cfg.heading_balance}, heading_bins={cfg.heading_bins}:"
                         " expected an exponent >= 0 and at least 1 sector")
    fg, bg = ray_pools(views, near, far)
    if not any(len(f) for f in fg):
        raise SmagaError("nerf4d: no foreground pixel of any training frame lies inside the visual hull")
    weights = (heading_weights(view_headings(warp, views), cfg.heading_bins, cfg.heading_balance)
               if cfg.heading_balance > 0 else None)
    gen = torch.Generator().manual_seed(seed)
    if cfg.deform_lr < 0 or not 0 <= cfg.deform_start < 1:
        raise SmagaError(f"nerf4d.deform_lr={cfg.deform_lr}, deform_start={cfg.deform_start}: expected a share of"
                         " lr >= 0 and a share of training in [0, 1)")
    opt = torch.optim.Adam(param_groups(model, cfg.lr, cfg.deform_lr, cfg.deform_start > 0), eps=1e-15)
    last: dict[str, float] = {}
    refinements = [{"iteration": 0.0, "voxels": float(occ.sum()), "mean_range": mean_range(near, far)}]
    prune_at = prune_iterations(cfg)
    times = torch.unique(torch.linspace(0, len(views) - 1, max(cfg.hull_prune_times, 1)).round().long())
    steps = torch.stack([pixel_steps(c) for c in views.cams]).to(views.dirs.device) if cfg.pixel_jitter else None
    if cfg.progressive_carry and (cfg.progressive_until <= 0 or not hasattr(model.deform, "carry_forward")):
        raise SmagaError(f"nerf4d.progressive_carry with progressive_until={cfg.progressive_until}, residual="
                         f"{model.spec.residual}: needs a progressive window and a residual with time slices")
    admitted = 0  # the last time slice of the residual the window has admitted (slice 0: the canonical frame)
    bar = tqdm(range(cfg.iterations), desc="nerf4d", unit="it", mininterval=2.0)
    for it in bar:
        if it in prune_at and it > 0:
            at = times.to(views.times.device)
            occ = refine_occupancy(model, grid, occ, views.times[at], cfg.hull_prune_opacity,
                                   cfg.hull_prune_margin, warp, views.origins[at])
            near, far = (r.to(near.device) for r in view_ranges(warp, views, grid, occ))
            fg, bg = ray_pools(views, near, far)
            refinements.append({"iteration": float(it), "voxels": float(occ.sum()), "mean_range": mean_range(near, far)})
        frac = it / max(cfg.iterations - 1, 1)
        for g in opt.param_groups:
            g["lr"] = g["base_lr"] * (cfg.lr_final_ratio
                                      + (1 - cfg.lr_final_ratio) * 0.5 * (1 + math.cos(math.pi * frac)))
        if frac < cfg.deform_start:  # the residual (the last group) waits while the field forms
            opt.param_groups[-1]["lr"] = 0.0
        if model.spec.geometry == "sdf":
            model.field.beta.fill_(sdf_beta(cfg, frac))
        allowed = None
        if cfg.progressive_until > 0:  # views from the canonical frame's neighbourhood first (docs/pgi.md)
            window = time_window(cfg, frac, warp.n_views)
            allowed = views.times.cpu() <= window
            if cfg.progressive_carry:
                admitted = carry_slices(model, window, admitted)
        vids, pix = sample_rays(fg, bg, cfg, gen, allowed, weights)
        o, d, n, f, rgb, mask = gather_rays(views, vids, pix, near, far)
        if steps is not None:  # [V, 2, 3]
            d = jitter_dirs(d, steps[vids.to(steps.device)], gen)
        out = render_rays(model, warp, grid, occ, o, d, n, f, views.times[vids.to(views.times.device)], cfg.samples,
                          generator=gen)
        terms = losses(model, out, rgb, mask, cfg, frac, deform_weights(out["x_sk"], warp, cfg))
        opt.zero_grad(set_to_none=True)
        terms["total"].backward()
        opt.step()
        if it % cfg.log_every == 0 or it == cfg.iterations - 1:
            last = {k: float(v.detach()) for k, v in terms.items()}
            last["psnr"] = -10 * math.log10(max(float((out["rgb"] - rgb).detach().pow(2).mean()), 1e-10))
            bar.set_postfix(loss=f"{last['total']:.4f}", psnr=f"{last['psnr']:.1f}")
            if live is not None:
                for k, v in last.items():
                    live.log_metric(f"train/{k}", v)
                live.next_step()
    return Fit(last, occ, near, far, refinements)


@torch.no_grad()
def silhouette_iou(model: NeRF4D, warp: SkeletonWarp, views: Views, grid: Grid, occ: torch.Tensor,
                   near: torch.Tensor, far: torch.Tensor, samples: int, stride: int, chunk: int = 8192) -> list[float]:
    """IoU of rendered alpha (> 0.5) against the mask (>= 0.5) for every `stride`-th training view."""
    ious = []
    for v in range(0, len(views), max(stride, 1)):
        pix = torch.nonzero(near[v] < far[v]).flatten()
        alpha = torch.zeros(near.shape[1], device=near.device)
        for s in range(0, len(pix), chunk):
            p = pix[s : s + chunk][None]
            o, d, n, f, _, _ = gather_rays(views, torch.tensor([v]), p, near, far)
            out = render_rays(model, warp, grid, occ, o, d, n, f, views.times[v : v + 1], samples, with_colour=False)
            alpha[p[0]] = out["alpha"][0]
        a, m = alpha.cpu() > 0.5, views.mask[v].flatten().cpu() >= 0.5
        union = int((a | m).sum())
        ious.append(float((a & m).sum()) / union if union else 1.0)
    return ious
