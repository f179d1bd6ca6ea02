"""Free-space carving of the distilled voxels with the 4D NeRF's own depth maps.

Classic space carving, run along the training rays so that it needs only the map the NeRF was trained
through (world -> skeleton canonical -> + residual), never its inverse (the residual is large, median
16-18 cm on skirt_long, and the two skeleton blends disagree by tens of cm away from the bones, so a
canonical voxel cannot be carried back into a view reliably). Each ray's samples more than `margin` in front
of its front depth (where `carve_quantile` of its alpha has accumulated; all of them where it did not
terminate) are free space in that view; canonicalised at the view's time, they vote for the canonical voxels
they land in, once per view. Samples from `margin` in front of the front depth to `margin` behind the
termination depth vote for "surface" instead. A voxel seen through in at least a given share of the views
that observe it (free or surface) is dropped. The front, not the termination depth, ends the free space
because a fuzzy surface's median lies inside it: carving up to the median cut the true surface in the very
views that see it face on.

Unlike the surface band (smaga.distill.depth), which keeps a voxel near *any* view's termination point, this
asks every view, which is what removes matter in front of the surface that one ray's depth put within the band.
The same rays count the views in which a voxel lies more than `margin` behind the termination depth (hidden):
matter hidden in nearly every view whose rays reach it is the inside of a fuzzy solid (`interior`).
See docs/pgi.md, "Distillation", and docs/experiments/pgi-free-space-carving.md.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import torch
from tqdm import tqdm

from smaga.distill.depth import RayDepths
from smaga.errors import SmagaError
from smaga.nerf4d import Grid, NeRF4D


def segment_samples(origin: torch.Tensor, dirs: torch.Tensor, start: torch.Tensor, stop: torch.Tensor,
                    step: float) -> torch.Tensor:
    """World points [n, 3] every `step` (camera depth) on each ray's segment [start, stop).

    origin [3]; dirs [R, 3] with camera z = 1; start, stop [R] camera depths (empty where stop <= start).
    """
    assert dirs.ndim == 2 and start.shape == stop.shape == (len(dirs),), (
        f"dirs {tuple(dirs.shape)}, start {tuple(start.shape)}, stop {tuple(stop.shape)}: expected [R, 3], [R], [R]"
    )
    length = (stop - start).clamp_min(0)
    if len(dirs) == 0 or float(length.max()) <= 0:
        return torch.zeros(0, 3)
    S = int(math.ceil(float(length.max()) / step))
    s = start[:, None] + (torch.arange(S, dtype=torch.float32) + 0.5) * step  # [R, S]
    valid = s < stop[:, None]
    return (origin + s[..., None] * dirs[:, None])[valid]


def canonical_voxels(model: NeRF4D, rays: RayDepths, hull: Grid, hull_occ: torch.Tensor, grid: Grid,
                     pts: torch.Tensor, t: int) -> torch.Tensor:
    """Distinct flat indices into `grid` of world points [n, 3] at time t, canonicalised as the NeRF does.

    Points whose skeleton-canonical position is outside the hull are dropped: the NeRF never evaluates them.
    """
    x_sk = rays.warp.canonicalise(pts[None], torch.tensor([t]))[0]
    x_sk = x_sk[hull.lookup(hull_occ, x_sk)]
    x_c = x_sk + model.offset(x_sk, torch.full((len(x_sk),), t, dtype=torch.long))
    ijk = torch.floor((x_c - torch.as_tensor(grid.lo, dtype=torch.float32)) / grid.voxel).long()
    size = torch.as_tensor(grid.shape)
    ijk = ijk[((ijk >= 0) & (ijk < size)).all(-1)]
    return torch.unique((ijk[:, 0] * size[1] + ijk[:, 1]) * size[2] + ijk[:, 2])


class Votes(NamedTuple):
    """Per voxel of a grid [X*Y*Z] int32: in how many views a free / surface / hidden sample lands in it."""

    free: torch.Tensor
    surface: torch.Tensor
    hidden: torch.Tensor


@torch.no_grad()
def carve_votes(model: NeRF4D, rays: RayDepths, hull: Grid, hull_occ: torch.Tensor, grid: Grid, margin: float,
                chunk: int = 4096) -> Votes:
    """In how many views a free, a surface and a hidden sample lands in each voxel of `grid`.

    Free: more than `margin` in front of the ray's front depth (the whole hull range where the ray did not
    terminate); surface: from there to `margin` behind its termination depth; hidden: the rest of a terminated
    ray's hull range. Samples are half a grid voxel apart along each ray.
    """
    n = int(torch.tensor(grid.shape).prod())
    votes = Votes(*(torch.zeros(n, dtype=torch.int32) for _ in range(3)))
    step = grid.voxel / 2
    for k in tqdm(range(len(rays.views)), desc="distill: carving", unit="view", mininterval=5.0):
        t = int(rays.views.times[k])
        pix = torch.nonzero(rays.near[k] < rays.far[k]).flatten()
        hits: list[list[torch.Tensor]] = [[], [], []]
        for s in range(0, len(pix), chunk):
            p = pix[s : s + chunk]
            near, far, depth, front = rays.near[k, p], rays.far[k, p], rays.depth[k, p], rays.front[k, p]
            o, d = rays.views.origins[k], rays.views.dirs[k, p]
            segments = ((near, torch.minimum(far, front - margin)),
                        (torch.maximum(near, front - margin), torch.minimum(far, depth + margin)),
                        (torch.maximum(near, depth + margin), far))  # empty where the ray did not terminate
            for hit, (a, b) in zip(hits, segments):
                hit.append(canonical_voxels(model, rays, hull, hull_occ, grid, segment_samples(o, d, a, b, step), t))
        for count, hit in zip(votes, hits):
            if hit:
                count[torch.unique(torch.cat(hit))] += 1
    return votes


def carved(free: torch.Tensor, surface: torch.Tensor, fraction: float) -> torch.Tensor:
    """[N] bool: voxels seen through in at least `fraction` of the views that observe them.

    free, surface: [N] view counts of `carve_votes`; a view observes a voxel when a free or a surface sample
    lands in it. Voxels no view observes are kept (nothing rules them out).
    """
    if not 0.0 < fraction <= 1.0:
        raise SmagaError(f"distill.carve_fraction {fraction}: expected a share of the observing views in (0, 1]")
    return (free >= 1) & (free >= fraction * (free + surface))


def interior(votes: Votes, fraction: float) -> torch.Tensor:
    """[N] bool: voxels hidden behind the surface in at least `fraction` of the views whose rays reach them.

    A surface of a body that turns in front of the camera faces some views and hides behind itself in the
    others; matter inside it is hidden in nearly all of them, seen only by the rays that end too deep.
    """
    if not 0.0 < fraction <= 1.0:
        raise SmagaError(f"distill.hidden_fraction {fraction}: expected a share of the views in (0, 1]")
    return (votes.hidden >= 1) & (votes.hidden >= fraction * (votes.free + votes.surface + votes.hidden))
