"""The 4D NeRF: skeleton canonicalisation + residual deformation + canonical K-Planes field, volume rendered.

Observed point x at view v (time t_v):  x_sk = skeleton_canonicalise(x, v);  x_c = x_sk + delta(x_sk, t_v);
density and colour = canonical_field(x_c, t_v).
Samples whose x_sk falls outside the visual hull are empty by construction (the field is never evaluated there),
which is what makes CPU training affordable.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from smaga.errors import SmagaError
from smaga.nerf4d.field import CanonicalField, OffsetVolume
from smaga.nerf4d.hull import Grid
from smaga.nerf4d.views import Views, gather_rays
from smaga.nerf4d.warp import SkeletonWarp

CHECKPOINT = "checkpoint.pt"  # the stage's networks, normalisation, hull and provenance (`save_checkpoint`)
# FieldSpec keys of checkpoints written up to commit 0429a94, and the only values this code can load
_RETIRED_SPEC = {"geometry": "density", "residual": "free", "motion_taus": []}


@dataclass
class FieldSpec:
    """Everything needed to rebuild the networks from a checkpoint (distill reads it, not the nerf4d config)."""

    plane_res: list[int]
    features: int
    hidden: int
    time_res: int
    deform_res: int


class NeRF4D(nn.Module):
    """Deformation + canonical field over a normalisation cube and `n_times` training frames."""

    def __init__(self, spec: FieldSpec, box_lo: np.ndarray, box_hi: np.ndarray, n_times: int) -> None:
        super().__init__()
        self.spec, self.n_times = spec, int(n_times)
        time_res = max(2, min(spec.time_res, self.n_times))
        self.field = CanonicalField(list(spec.plane_res), time_res, spec.features, spec.hidden)
        self.deform = OffsetVolume(spec.deform_res, time_res)
        lo, hi = torch.as_tensor(box_lo, dtype=torch.float32), torch.as_tensor(box_hi, dtype=torch.float32)
        self.register_buffer("centre", (lo + hi) / 2)
        self.register_buffer("radius", ((hi - lo).max() / 2).reshape(()))

    def normalise(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.centre) / self.radius

    def time_coord(self, views: torch.Tensor) -> torch.Tensor:
        """View indices [n] -> time in [-1, 1] (view 0, the canonical frame, is -1)."""
        return views.float() * (2.0 / max(self.n_times - 1, 1)) - 1.0

    def offset(self, x_sk: torch.Tensor, views: torch.Tensor) -> torch.Tensor:
        """Residual deformation [n, 3] (metres) of skeleton-canonicalised points [n, 3] at views [n]."""
        return self.deform(self.normalise(x_sk), self.time_coord(views))

    def canonical(self, x_c: torch.Tensor, views: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Canonical points [n, 3] at the times of views [n] -> density [n] (1/m), rgb [n, 3]."""
        return self.field(self.normalise(x_c), self.time_coord(views))


def render_rays(
    model: NeRF4D,
    warp: SkeletonWarp,
    grid: Grid,
    occupancy: torch.Tensor,
    origins: torch.Tensor,
    dirs: torch.Tensor,
    near: torch.Tensor,
    far: torch.Tensor,
    views: torch.Tensor,
    samples: int,
    generator: torch.Generator | None = None,
    with_colour: bool = True,
    with_surface: bool = False,
    front_quantile: float = 0.5,
) -> dict[str, torch.Tensor]:
    """Volume render rays of V views, R rays each, black background.

    Args:
        origins, dirs: [V, R, 3]; a point at camera depth s is origin + s * dir (dir has camera z = 1).
        near, far: [V, R] depth range (from the hull); views: [V] view indices.
        generator: stratified jitter of the samples when given (training), mid-points otherwise.
        with_surface: also return `surface` [V, R, 3], the canonical position (x_sk + offset) of each ray's
            median-weight sample (where half of the ray's alpha has accumulated: its termination point), and
            `depth` [V, R], that sample's camera depth, and `front_depth` [V, R], the camera depth of the first
            sample where `front_quantile` of the ray's alpha has accumulated (the median's at 0.5).

    Returns:
        rgb [V, R, 3], alpha [V, R], and over the evaluated (in-hull) samples: opacity [m], occluded [m]
        (1 - transmittance in front, detached), offset [m, 3], x_sk [m, 3], view [m].
    """
    V, R, _ = origins.shape
    assert dirs.shape == (V, R, 3) and near.shape == (V, R) and far.shape == (V, R), (
        f"dirs {tuple(dirs.shape)}, near {tuple(near.shape)}, far {tuple(far.shape)} vs origins {(V, R, 3)}"
    )
    assert views.shape == (V,), f"views {tuple(views.shape)} != [{V}]"
    S, dev = samples, origins.device
    # the jitter is drawn on the CPU generator so a seed gives the same samples on every device
    u = torch.rand(V, R, S, generator=generator).to(dev) if generator is not None else torch.full((V, R, S), 0.5, device=dev)
    step = (far - near) / S  # [V, R]
    s = near[..., None] + (torch.arange(S, dtype=torch.float32, device=dev) + u) * step[..., None]  # [V, R, S]
    pts = origins[:, :, None] + s[..., None] * dirs[:, :, None]  # [V, R, S, 3]
    x_sk = warp.canonicalise(pts.reshape(V, R * S, 3), views).reshape(V, R, S, 3)
    keep = grid.lookup(occupancy, x_sk)  # [V, R, S]
    view_of = views[:, None, None].expand(V, R, S)[keep]
    xk = x_sk[keep]
    off = model.offset(xk, view_of)
    if with_colour:
        sigma, rgb = model.canonical(xk + off, view_of)
    else:
        sigma = model.canonical(xk + off, view_of)[0]
    delta = (step * dirs.norm(dim=-1))[..., None].expand(V, R, S)[keep]  # sample spacing in metres
    opacity = 1.0 - torch.exp(-sigma * delta)
    alpha_full = torch.zeros(V, R, S, device=dev).masked_scatter(keep, opacity)
    trans = torch.cumprod(torch.cat([torch.ones(V, R, 1, device=dev), 1.0 - alpha_full[..., :-1] + 1e-10], -1), -1)
    weights = trans * alpha_full
    # how much of each evaluated sample is hidden behind what lies in front of it (no gradient through the
    # front): matter there never shows in this view, so the occlusion loss may empty it without any cost
    occluded = (1.0 - trans.detach())[keep]
    out = {"alpha": weights.sum(-1), "opacity": opacity, "occluded": occluded, "offset": off, "x_sk": xk,
           "view": view_of}
    if with_surface:
        cum = torch.cumsum(weights, -1)
        def first_reaching(q: float) -> torch.Tensor:  # [V, R]: the first sample with q of the ray's alpha in front
            return (cum < q * out["alpha"][..., None]).sum(-1).clamp(max=S - 1)

        median = first_reaching(0.5)
        xc_full = torch.zeros(V, R, S, 3, device=dev).masked_scatter(keep[..., None].expand(V, R, S, 3), xk + off)
        out["surface"] = torch.gather(xc_full, 2, median[..., None, None].expand(V, R, 1, 3))[:, :, 0]
        out["depth"] = torch.gather(s, 2, median[..., None])[..., 0]
        front = median if front_quantile == 0.5 else first_reaching(front_quantile)
        out["front_depth"] = torch.gather(s, 2, front[..., None])[..., 0]
    if with_colour:
        rgb_full = torch.zeros(V, R, S, 3, device=dev).masked_scatter(keep[..., None].expand(V, R, S, 3), rgb)
        out["rgb"] = (weights[..., None] * rgb_full).sum(-2)
    return out


def save_checkpoint(path: Path, model: NeRF4D, grid: Grid, occupancy: torch.Tensor, meta: dict[str, Any]) -> None:
    """Networks, normalisation, hull and provenance in one torch file (loadable with weights_only=True)."""
    doc = {
        "spec": asdict(model.spec),
        "state": model.state_dict(),
        "n_times": model.n_times,
        "box": [(model.centre - model.radius).tolist(), (model.centre + model.radius).tolist()],
        "hull": {"lo": grid.lo.tolist(), "voxel": grid.voxel, "shape": list(grid.shape), "occupancy": occupancy.cpu()},
        "meta": meta,
    }
    torch.save(doc, path)


def _current_spec(path: Path, spec: dict[str, Any]) -> dict[str, Any]:
    """A checkpoint's spec without the keys of options retired after commit 0429a94, which it may carry only at
    the values of today's model (a density field with a free residual)."""
    spec = dict(spec)
    for key, value in _RETIRED_SPEC.items():
        got = spec.pop(key, value)
        if got != value:
            raise SmagaError(f"{path}: trained with {key}={got!r}, an option retired after commit 0429a94 (retrain"
                             " with `smaga nerf4d`, or load it at that commit)")
    return spec


def load_checkpoint(path: Path) -> tuple[NeRF4D, Grid, torch.Tensor, dict[str, Any]]:
    """Rebuild (model, hull grid, hull occupancy, meta) from `save_checkpoint`'s file."""
    path = Path(path)
    if not path.is_file():
        raise SmagaError(f"{path}: 4D NeRF checkpoint not found (run `smaga nerf4d`)")
    try:
        doc = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # truncated, foreign or crafted: the safe unpickler's failures are all bad input
        raise SmagaError(f"{path}: unreadable checkpoint ({type(err).__name__}: {str(err).splitlines()[0]})") from None
    try:
        spec = FieldSpec(**_current_spec(path, doc["spec"]))
        model = NeRF4D(spec, np.asarray(doc["box"][0]), np.asarray(doc["box"][1]), doc["n_times"])
        model.load_state_dict(doc["state"])
        h = doc["hull"]
        grid = Grid(lo=np.asarray(h["lo"]), voxel=float(h["voxel"]), shape=tuple(h["shape"]))
    except (KeyError, TypeError, RuntimeError) as err:
        raise SmagaError(f"{path}: not a smaga 4D NeRF checkpoint ({err})") from None
    return model.eval(), grid, h["occupancy"].bool(), doc["meta"]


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
