"""Occupancy refinement: the visual hull shrunk to where the 4D NeRF has put matter.

The carved hull is loose (one camera: each pixel's depth range averages 0.7 m on skirt_long), so `samples`
stratified samples per ray lie about 3 cm apart and the fitted surface cannot be sharper than that. Once the
field has formed, hull voxels whose density stays negligible at every sampled time are dropped (as
instant-NGP's and NerfAcc's occupancy grids do), the survivors are grown back by a margin, and the depth
ranges are recomputed: the same samples then crowd around the surface. The density is taken at the maximum
over time, so the places a swinging skirt visits only sometimes are kept.
"""

from __future__ import annotations

import torch
from scipy import ndimage

from smaga.nerf4d.hull import Grid
from smaga.nerf4d.model import NeRF4D
from smaga.nerf4d.warp import SkeletonWarp


def _sub_voxel_offsets(n: int) -> torch.Tensor:
    """[n^3, 3] offsets in voxel units of an n x n x n lattice of points inside a voxel (cell centres)."""
    a = (torch.arange(n, dtype=torch.float32) + 0.5) / n - 0.5
    return torch.stack(torch.meshgrid(a, a, a, indexing="ij"), -1).reshape(-1, 3)


@torch.no_grad()
def voxel_max_opacity(model: NeRF4D, grid: Grid, occupancy: torch.Tensor, times: torch.Tensor, sub: int = 2,
                      chunk: int = 65536, warp: SkeletonWarp | None = None,
                      eyes: torch.Tensor | None = None) -> torch.Tensor:
    """Per occupied voxel [K] (C order): the largest opacity 1 - exp(-sigma * voxel) of the field over `sub`^3
    points inside the voxel (skeleton-canonical coordinates, then the residual offset) and over view indices
    `times` [T]. warp and eyes [T, 3] (the times' camera centres): needed by the across-view residual."""
    assert not model.needs_eye or (warp is not None and eyes is not None and eyes.shape == (len(times), 3)), (
        "the across-view residual needs the warp and one camera centre per time")
    dev = model.centre.device
    centres = grid.centres()[occupancy.flatten().cpu()].to(dev)
    pts = (centres[:, None] + grid.voxel * _sub_voxel_offsets(sub).to(dev)).reshape(-1, 3)  # [K * s, 3]
    best = torch.zeros(pts.shape[0], device=dev)
    for s in range(0, pts.shape[0], chunk):
        x = pts[s : s + chunk]
        w = warp.canonical_weights(x) if model.needs_eye else None  # the same at every time
        for i, t in enumerate(times.tolist()):
            v = torch.full((x.shape[0],), int(t), dtype=torch.long, device=dev)
            eye_sk = warp.canonical_eye(x, int(t), eyes[i], w) if model.needs_eye else None
            sigma = model.canonical(x + model.offset(x, v, eye_sk), v)[0]
            best[s : s + chunk] = torch.maximum(best[s : s + chunk], sigma)
    sigma_max = best.reshape(centres.shape[0], -1).amax(1)
    return 1.0 - torch.exp(-sigma_max * grid.voxel)


def refine_occupancy(model: NeRF4D, grid: Grid, occupancy: torch.Tensor, times: torch.Tensor, min_opacity: float,
                     margin: int, warp: SkeletonWarp | None = None, eyes: torch.Tensor | None = None) -> torch.Tensor:
    """The hull [X, Y, Z] bool without voxels below `min_opacity` at every time, grown back by `margin` voxels
    (inside the previous hull only: refinement never adds space the masks carved away). Never empty: a field
    with nothing above the threshold keeps its hull. warp, eyes: as in `voxel_max_opacity`."""
    opacity = voxel_max_opacity(model, grid, occupancy, times, warp=warp, eyes=eyes)
    keep = torch.zeros(occupancy.numel(), dtype=torch.bool)
    keep[torch.nonzero(occupancy.flatten().cpu()).flatten()] = (opacity >= min_opacity).cpu()
    if not keep.any():
        return occupancy
    grown = keep.reshape(grid.shape).numpy()
    if margin > 0:
        grown = ndimage.binary_dilation(grown, iterations=margin)
    return torch.as_tensor(grown).to(occupancy.device) & occupancy
