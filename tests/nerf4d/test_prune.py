"""Occupancy refinement against an analytic density: a ball that sits somewhere else at one time."""

import numpy as np
import torch
from scipy import ndimage

from smaga.nerf4d.hull import Grid
from smaga.nerf4d.prune import refine_occupancy, voxel_max_opacity


class BallField(torch.nn.Module):
    """Density `level` inside a ball of radius r around centre(t), 0 outside; no residual offset. The same
    interface as NeRF4D's `offset` / `canonical`, with a closed form to compare against."""

    def __init__(self, centres: dict[int, tuple[float, float, float]], r: float, level: float) -> None:
        super().__init__()
        self.register_buffer("centre", torch.zeros(3))
        self.centres, self.r, self.level = centres, r, level

    needs_eye = False

    def offset(self, x, views, eye_sk=None):
        return torch.zeros_like(x)

    def canonical(self, x, views):
        c = torch.stack([torch.tensor(self.centres.get(int(v), (9.0, 9.0, 9.0))) for v in views.tolist()])
        inside = (x - c).norm(dim=-1) <= self.r
        return inside.float() * self.level, torch.zeros(len(x), 3)


def _grid():
    return Grid.around(np.zeros(3), np.ones(3), 20)  # 5 cm voxels


def test_opacity_is_the_max_over_sub_points_and_times():
    grid = _grid()
    occ = torch.ones(grid.shape, dtype=torch.bool)
    field = BallField({0: (0.3, 0.3, 0.3), 1: (0.7, 0.7, 0.7)}, r=0.1, level=40.0)
    op = voxel_max_opacity(field, grid, occ, torch.tensor([0, 1]), sub=2).reshape(grid.shape)
    full = 1 - np.exp(-40.0 * grid.voxel)
    x = grid.centres().reshape(*grid.shape, 3)
    for c in ((0.3, 0.3, 0.3), (0.7, 0.7, 0.7)):  # both balls' voxels are seen: the max over time
        d = (x - torch.tensor(c)).norm(dim=-1)
        assert torch.allclose(op[d < 0.1 - grid.voxel], torch.tensor(full, dtype=torch.float32))
    far = torch.minimum(*((x - torch.tensor(c)).norm(dim=-1) for c in ((0.3,) * 3, (0.7,) * 3)))
    assert (op[far > 0.1 + grid.voxel] == 0).all()
    only_t0 = voxel_max_opacity(field, grid, occ, torch.tensor([0]), sub=2).reshape(grid.shape)
    assert (only_t0[(x - torch.tensor((0.7,) * 3)).norm(dim=-1) < 0.05] == 0).all()  # time 1 not asked


def test_refine_keeps_matter_grows_a_margin_and_stays_inside_the_hull():
    grid = _grid()
    hull = torch.zeros(grid.shape, dtype=torch.bool)
    hull[2:18, 2:18, 2:11] = True  # the old hull cuts the ball at z = 0.55
    field = BallField({0: (0.5, 0.5, 0.5)}, r=0.12, level=40.0)
    times = torch.tensor([0])
    for margin in (0, 2):
        new = refine_occupancy(field, grid, hull, times, min_opacity=0.02, margin=margin)
        op = torch.zeros(grid.shape)
        op[hull] = voxel_max_opacity(field, grid, hull, times)
        expect = (op >= 0.02).numpy()
        if margin:
            expect = ndimage.binary_dilation(expect, iterations=margin)
        assert torch.equal(new, torch.as_tensor(expect) & hull)
        assert not new[:, :, 11:].any() and 0 < int(new.sum()) < int(hull.sum())
    empty = BallField({}, r=0.1, level=40.0)  # nothing anywhere: the hull is kept, not emptied
    assert torch.equal(refine_occupancy(empty, grid, hull, times, 0.02, 1), hull)
