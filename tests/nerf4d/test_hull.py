import numpy as np
import torch

from smaga.nerf4d.hull import Grid, carve, depth_ranges, dilate_masks, project
from tests.helpers import look_at_camera, render_ball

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


def _inside_per_view(x, cams, masks):
    """[V, P] bool, one point and view at a time: the point is in the view's mask or outside its image."""
    out = np.ones((len(cams), len(x)), bool)
    for v, cam in enumerate(cams):
        for i in range(len(x)):
            uv, z = project(x[i : i + 1], cam)
            u, w = int(np.floor(float(uv[0, 0]))), int(np.floor(float(uv[0, 1])))
            if float(z[0]) > 1e-6 and 0 <= u < masks.shape[2] and 0 <= w < masks.shape[1]:
                out[v, i] = masks[v, w, u] >= 0.5
    return out


def test_weighted_votes_match_a_per_point_share_of_the_weights():
    cams = _ring()
    masks = np.stack([render_ball(CENTRE, R, c)[1] for c in cams])
    rng = np.random.default_rng(3)
    x = torch.as_tensor(CENTRE + rng.uniform(-0.45, 0.45, (300, 3)), dtype=torch.float32)
    weights = torch.as_tensor(rng.uniform(0.1, 2.0, len(cams)))
    inside = _inside_per_view(x, cams, masks)
    share = (weights.numpy()[:, None] * inside).sum(0) / float(weights.sum())
    for f in (0.5, 0.8, 0.95, 1.0):
        got = carve(lambda v: x, cams, masks, f, 0, weights=weights).numpy()
        assert (got == (share >= f - 1e-9)).all(), f
        # unit weights are the unweighted test
        assert (carve(lambda v: x, cams, masks, f, 0, weights=torch.ones(len(cams))) ==
                carve(lambda v: x, cams, masks, f, 0)).all()
    assert 0 < (share >= 0.95).sum() < (share >= 0.5).sum() < len(x)  # the shares tested are not all alike


def test_a_heavy_view_rules_out_what_many_light_ones_let_through():
    # 23 views hold the point, one does not: as a lone side-on view among many frontal ones
    cams = _ring()
    masks = np.ones((len(cams), 48, 48))
    masks[0] = 0
    x = torch.as_tensor(CENTRE[None], dtype=torch.float32)
    assert carve(lambda v: x, cams, masks, 0.95, 0)  # 23 of 24 votes
    weights = torch.full((len(cams),), 1.0 / (len(cams) - 1))
    weights[0] = 1.0  # half of the votes, as heading_weights gives a sector of its own
    assert not carve(lambda v: x, cams, masks, 0.95, 0, weights=weights)
    assert carve(lambda v: x, cams, masks, 0.5, 0, weights=weights)
