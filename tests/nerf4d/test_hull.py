import numpy as np
import torch

from smaga.nerf4d.hull import Grid, carve, depth_ranges, dilate_masks, project
from tests.conftest import look_at_camera, render_ball

CENTRE = np.array([0.0, 0.0, 1.0])
R = 0.3


def _ring(size=48):
    cams = []
    for elev in (-0.6, 0.0, 0.6):
        for az in np.radians(np.arange(0, 360, 45)):
            eye = CENTRE + 3.0 * np.array([np.cos(az) * np.cos(elev), np.sin(az) * np.cos(elev), np.sin(elev)])
            cams.append(look_at_camera(eye, CENTRE, size))
    return cams


def test_carves_a_ball():
    cams = _ring()
    masks = np.stack([render_ball(CENTRE, R, c)[1] for c in cams])
    grid = Grid.around(CENTRE - 0.6, CENTRE + 0.6, 40)
    x = grid.centres()
    occ = carve(lambda v: x, cams, masks, min_fraction=1.0, dilate_px=0)
    r = (x.double() - torch.as_tensor(CENTRE)).norm(dim=1)
    pixel = 3.0 * np.tan(np.radians(20)) / 24  # metres per pixel at the ball
    assert occ[r < R - pixel].all()  # nothing of the ball is carved
    assert not occ[r > R * 1.15 + pixel].any()  # 24 views leave at most a thin polyhedral excess
    # one view that misses a point is outvoted when min_fraction < 1
    masks[0] = 0
    assert not carve(lambda v: x, cams, masks, 1.0, 0).any()
    assert carve(lambda v: x, cams, masks, 0.9, 0)[r < R - pixel].all()


def test_points_outside_a_view_are_not_carved_by_it():
    cams = _ring()[:1]
    x = torch.tensor([[50.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    masks = np.zeros((1, 48, 48))
    masks[0, 20:28, 20:28] = 1
    assert carve(lambda v: x, cams, masks, 1.0, 0).tolist() == [True, True, False]


def test_depth_ranges_bracket_the_surface():
    cam = _ring()[8]  # elevation 0, azimuth 0: on +x at 3 m, looking at the centre
    sphere = np.random.default_rng(0).normal(size=(20000, 3))
    pts = torch.as_tensor(CENTRE + R * sphere / np.linalg.norm(sphere, axis=1, keepdims=True), dtype=torch.float32)
    near, far = depth_ranges(lambda v: pts, [cam], radius=0.01)
    c = 24 * 48 + 24  # the pixel whose ray passes (almost) through the centre
    n, f = float(near[0].flatten()[c]), float(far[0].flatten()[c])
    assert 3.0 - R - 0.05 <= n <= 3.0 - R and 3.0 + R <= f <= 3.0 + R + 0.05
    assert (near[0] > far[0]).flatten()[0]  # a corner pixel sees nothing


def test_mask_threshold_keeps_partly_covered_pixels():
    masks = np.zeros((1, 6, 6))
    masks[0, 2, 2], masks[0, 2, 3], masks[0, 4, 4] = 1.0, 0.3, 0.01
    assert dilate_masks(masks, 0).sum() == 1  # the mask's own edge: >= 0.5
    assert [tuple(p) for p in np.argwhere(dilate_masks(masks, 0, 0.2)[0])] == [(2, 2), (2, 3)]
    assert not dilate_masks(masks, 0, 0.2)[0, 4, 4]  # 0.01 is not above 0.2
    assert dilate_masks(masks, 0, 0.0)[0, 4, 4]  # any coverage counts at 0
    # a point that projects onto the 0.3 pixel survives carving only with the lower threshold
    cam = _ring(6)[8]
    x = torch.as_tensor(CENTRE[None], dtype=torch.float32)
    uv, _ = project(x, cam)
    masks = np.zeros((1, 6, 6))
    masks[0, int(uv[0, 1]), int(uv[0, 0])] = 0.3
    assert not carve(lambda v: x, [cam], masks, 1.0, 0)[0]
    assert carve(lambda v: x, [cam], masks, 1.0, 0, mask_threshold=0.1)[0]
