"""Free-space carving on a closed-form scene: one camera, a plane of termination depths, an identity warp."""

import numpy as np
import pytest
import torch

from smaga.distill.carve import Votes, carve_votes, carved, interior, segment_samples
from smaga.distill.depth import RayDepths
from smaga.errors import SmagaError
from smaga.io.subject import Camera
from smaga.nerf4d import FieldSpec, Grid, NeRF4D, Views, pixel_dirs

SIZE, PLANE, MARGIN = 8, 1.0, 0.1  # pixels; the plane's camera depth; metres


class IdentityWarp:
    """The canonical frame's skeleton warp: observation space is canonical space."""

    def canonicalise(self, x: torch.Tensor, views: torch.Tensor) -> torch.Tensor:
        return x


def _scene(no_hit_pixel: int | None = None, front: float = PLANE):
    cam = Camera(K=np.array([[10.0, 0, SIZE / 2], [0, 10.0, SIZE / 2], [0, 0, 1]]), w2c=np.eye(4), width=SIZE,
                 height=SIZE)
    o, d = pixel_dirs(cam)
    n = SIZE * SIZE
    views = Views([cam], torch.zeros(1, dtype=torch.long), torch.zeros(1, SIZE, SIZE, 3), torch.ones(1, SIZE, SIZE),
                  o[None], d[None])
    depth = torch.full((1, n), PLANE)
    if no_hit_pixel is not None:
        depth[0, no_hit_pixel] = float("inf")  # that ray never terminated: all of it is free space
    front_depth = torch.where(torch.isfinite(depth), torch.tensor(front), depth)
    rays = RayDepths(points=np.zeros((0, 3), np.float32), depth=depth, front=front_depth,
                     near=torch.full((1, n), 0.5), far=torch.full((1, n), 1.5), views=views,
                     warp=IdentityWarp())  # type: ignore[arg-type]
    grid = Grid(lo=np.array([-0.5, -0.5, 0.5]), voxel=0.05, shape=(20, 20, 20))
    model = NeRF4D(FieldSpec([4, 8], 2, 4, 8, 4), np.array([-1.0, -1, 0]), np.array([1.0, 1, 2]), 2)  # zero offset
    return rays, grid, model, d


def _flat(grid: Grid, p: torch.Tensor) -> int:
    i, j, k = np.floor((p.numpy() - grid.lo) / grid.voxel).astype(int)
    return int((i * grid.shape[1] + j) * grid.shape[2] + k)


def test_a_voxel_in_front_of_the_plane_is_carved_one_on_it_is_kept():
    rays, grid, model, d = _scene()
    free, surface, hidden = carve_votes(model, rays, grid, torch.ones(grid.shape, dtype=torch.bool), grid, MARGIN)
    ray = d[4 * SIZE + 4]  # pixel (4, 4); dirs have camera z = 1, so a point at depth s is s * ray
    front, on, behind = _flat(grid, 0.72 * ray), _flat(grid, PLANE * ray), _flat(grid, 1.3 * ray)
    assert (free[front], surface[front], hidden[front]) == (1, 0, 0)
    assert (free[on], surface[on], hidden[on]) == (0, 1, 0)
    assert (free[behind], surface[behind], hidden[behind]) == (0, 0, 1)  # behind the plane: this view cannot see it
    drop = carved(free, surface, 0.5)
    assert drop[front] and not drop[on] and not drop[behind]
    # a voxel just inside the margin is not free: it may be the same surface, seen a little off
    assert not drop[_flat(grid, (PLANE - 0.6 * MARGIN) * ray)]


def test_free_space_ends_at_the_front_depth():
    # a fuzzy surface: its alpha starts accumulating at 0.8 m (the front), its median is the plane at 1 m
    rays, grid, model, d = _scene(front=0.8)
    free, surface, _ = carve_votes(model, rays, grid, torch.ones(grid.shape, dtype=torch.bool), grid, MARGIN)
    ray = d[4 * SIZE + 4]
    before, fuzz, on = _flat(grid, 0.62 * ray), _flat(grid, 0.82 * ray), _flat(grid, PLANE * ray)
    assert (free[before], surface[before]) == (1, 0)
    assert (free[fuzz], surface[fuzz]) == (0, 1)  # free from the median's view (more than MARGIN in front of 1 m)
    assert (free[on], surface[on]) == (0, 1)


def test_a_ray_that_never_terminated_carves_its_whole_length():
    pixel = 2 * SIZE + 5
    rays, grid, model, d = _scene(no_hit_pixel=pixel)
    free, surface, hidden = carve_votes(model, rays, grid, torch.ones(grid.shape, dtype=torch.bool), grid, MARGIN)
    on, behind = _flat(grid, PLANE * d[pixel]), _flat(grid, 1.3 * d[pixel])
    assert free[on] == 1 and carved(free, surface, 0.5)[on]
    assert (free[behind], hidden[behind]) == (1, 0)  # nothing stopped the ray, so nothing hides behind it


def test_votes_skip_samples_outside_the_hull():
    rays, grid, model, d = _scene()
    hull = torch.ones(grid.shape, dtype=torch.bool)
    hull[:, :, :8] = False  # camera depths below 0.9 m
    free, _, _ = carve_votes(model, rays, grid, hull, grid, MARGIN)
    assert free[_flat(grid, 0.72 * d[4 * SIZE + 4])] == 0


def test_carved_is_a_share_of_the_observing_views():
    free, surface = torch.tensor([0, 1, 2, 5, 0]), torch.tensor([0, 9, 2, 0, 4])
    assert carved(free, surface, 0.2).tolist() == [False, False, True, True, False]
    with pytest.raises(SmagaError, match="carve_fraction"):
        carved(free, surface, 0.0)


def test_interior_is_a_share_of_the_views_whose_rays_reach_a_voxel():
    # a surface seen face on by some views and from behind by the others vs. matter inside it
    votes = Votes(free=torch.tensor([0, 0, 1, 0]), surface=torch.tensor([5, 1, 0, 0]),
                  hidden=torch.tensor([5, 39, 11, 0]))  # hidden in 1/2, 39/40, 11/12 and none of the views
    assert interior(votes, 0.9).tolist() == [False, True, True, False]
    assert interior(votes, 0.95).tolist() == [False, True, False, False]
    with pytest.raises(SmagaError, match="hidden_fraction"):
        interior(votes, 0.0)


def test_segment_samples_are_evenly_spaced_and_stop_early():
    dirs = torch.tensor([[0.0, 0, 1], [0.0, 0, 1]])
    pts = segment_samples(torch.zeros(3), dirs, torch.tensor([1.0, 1.0]), torch.tensor([1.4, 0.9]), 0.1)
    np.testing.assert_allclose(pts[:, 2].numpy(), [1.05, 1.15, 1.25, 1.35], atol=1e-6)  # the second ray: none
