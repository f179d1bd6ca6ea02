"""What distill's rules test, per voxel of the canonical grid, gathered once; and the rules themselves.

`smaga distill` keeps a voxel when its time-averaged density passes the threshold, it lies near a
training ray's termination point (the surface band), enough views do not see through it (carving), not nearly all
of them see it hidden (interior), and enough views' silhouettes hold it (silhouette consistency). The first two
tests' inputs and the three vote counts depend only on the model and the rays, not on the rules' shares, so they
are gathered once (`gather`) and the rules applied after (`select`). The stage runs the two back to back;
`smaga experiment distill` applies many settings of the shares to one gathering (docs/pgi.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from scipy.spatial import cKDTree

from smaga.distill.carve import Votes, carve_votes, carved, interior
from smaga.distill.config import DistillConfig
from smaga.distill.depth import RayDepths
from smaga.distill.grid import frame_samples, time_averaged_density
from smaga.nerf4d import Grid, NeRF4D, held

# canonical points [N, 3] -> the views' votes for them being inside the masks [N] and the votes' total
SilhouetteVotes = Callable[[torch.Tensor], tuple[torch.Tensor, float]]


@dataclass
class Evidence:
    """Per voxel of `grid` (flattened, [G]): the rules' inputs. The band and the silhouette votes are evaluated
    only where the density exceeds `floor` (and, for the votes, in the band); elsewhere they are False / 0."""

    grid: Grid
    x: torch.Tensor  # [G, 3] voxel centres
    density: torch.Tensor  # [G] time-averaged density (1/m), 0 outside the NeRF's hull
    floor: float  # the lowest threshold the rules may use
    band: np.ndarray | None  # [G] bool: within surface_band of a termination point; None: no band
    votes: Votes | None  # carving's free / surface / hidden view counts; None: no carving
    silhouette: torch.Tensor | None  # [G] float64 silhouette votes; None: no silhouette test
    silhouette_total: float = 0.0


def near_surface(x: np.ndarray, surface: np.ndarray, band: float) -> np.ndarray:
    """[N] bool: points [N, 3] within `band` metres of a termination point [P, 3]."""
    if len(surface) == 0:
        return np.zeros(len(x), bool)
    dist, _ = cKDTree(surface).query(x, k=1, distance_upper_bound=band * 1.0001)
    return dist <= band


def gather(model: NeRF4D, hull: Grid, hull_occ: torch.Tensor, c: DistillConfig, device: str = "cpu",
           rays: RayDepths | None = None, silhouette: SilhouetteVotes | None = None,
           floor: float | None = None) -> Evidence:
    """The rules' inputs on distill's grid around the NeRF's hull. rays: the training rays' termination points and
    depth maps (the band with c.surface_band > 0, carving's votes with c.carve_margin > 0); silhouette: the
    silhouette test's votes (None: no test); floor: the lowest threshold to be tested (default c.threshold)."""
    floor = c.threshold if floor is None else floor
    hi = hull.lo + np.asarray(hull.shape) * hull.voxel
    grid = Grid.around(hull.lo, hi, c.grid_resolution)
    x = grid.centres()
    inside = hull.lookup(hull_occ, x)  # the NeRF never puts matter outside its hull
    times = frame_samples(model.n_times, c.time_samples)
    density = torch.zeros(x.shape[0])
    model = model.to(device)
    density[inside] = time_averaged_density(model, x[inside].to(device), times).cpu()
    candidate = (density > floor).numpy()
    band = None
    if rays is not None and c.surface_band > 0:
        band = np.zeros(len(x), bool)
        band[candidate] = near_surface(x[candidate].numpy(), rays.points, c.surface_band)
        candidate &= band
    votes = None
    if rays is not None and c.carve_margin > 0:
        votes = carve_votes(model.cpu(), rays, hull, hull_occ, grid, c.carve_margin)
        model.to(device)
    sil, total = None, 0.0
    if silhouette is not None:
        sil = torch.zeros(len(x), dtype=torch.float64)
        if candidate.any():
            sil[torch.as_tensor(candidate)], total = silhouette(x[candidate])
    return Evidence(grid, x, density, floor, band, votes, sil, total)


def select(ev: Evidence, c: DistillConfig) -> tuple[np.ndarray, dict[str, int]]:
    """[G] bool: the voxels c's rules keep, applied in the stage's order (threshold, band, carving, interior,
    silhouettes), and how many each of the last three dropped ({carved, interior, outside})."""
    assert c.threshold >= ev.floor, f"threshold {c.threshold} below the evidence's floor {ev.floor}"
    keep = ev.density.numpy() > c.threshold
    if ev.band is not None:
        keep &= ev.band
    counts = {"carved": 0, "interior": 0, "outside": 0}
    if ev.votes is not None and keep.any():
        drop = keep & carved(ev.votes.free, ev.votes.surface, c.carve_fraction).numpy()
        keep &= ~drop
        counts["carved"] = int(drop.sum())
        if c.hidden_fraction > 0:
            drop = keep & interior(ev.votes, c.hidden_fraction).numpy()
            keep &= ~drop
            counts["interior"] = int(drop.sum())
    if ev.silhouette is not None and c.silhouette_fraction > 0 and keep.any():
        drop = keep & ~held(ev.silhouette, ev.silhouette_total, c.silhouette_fraction).numpy()
        keep &= ~drop
        counts["outside"] = int(drop.sum())
    return keep, counts
