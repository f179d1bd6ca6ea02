"""Training rays of the 4D NeRF: pixel rays against projection; the views of a batch, drawn uniformly or balanced by
heading, against closed forms."""

import numpy as np
import pytest
import torch

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.io.ply import read_ply
from smaga.io.subject import Poses
from smaga.nerf4d import SkeletonWarp, Views, heading_weights, pixel_dirs, sample_rays, view_headings
from smaga.nerf4d.config import NeRF4DConfig
from smaga.nerf4d.hull import project
from smaga.stages import run_stage
from tests.helpers import look_at_camera
from tests.helpers.spinning_ball import RADIUS, ball_centre, make_spinning_ball

SIZE = 16


def _cam():
    return look_at_camera(np.array([0.4, -3.0, 1.2]), np.array([0.0, 0.0, 1.0]), SIZE)


def test_pixel_rays_pass_through_the_pixel_centres_at_unit_depth():
    cam = _cam()
    o, d = pixel_dirs(cam)
    uv, z = project(o + 2.0 * d, cam)
    torch.testing.assert_close(z, torch.full_like(z, 2.0), atol=1e-5, rtol=0)
    v, u = np.mgrid[0:SIZE, 0:SIZE] + 0.5
    want = torch.as_tensor(np.stack([u, v], -1).reshape(-1, 2), dtype=torch.float32)
    torch.testing.assert_close(uv, want, atol=1e-4, rtol=0)


def _turning_warp(yaw: np.ndarray) -> SkeletonWarp:
    """A two-joint chain whose root turns about +Z by yaw[t] (radians) at frame t."""
    T = len(yaw)
    rot = np.zeros((T, 2, 3), np.float32)
    rot[:, 0, 2] = yaw
    rest = np.array([[0, 0, 1.0], [0, 0, 1.5]], np.float32)
    return SkeletonWarp(Poses(["root", "top"], np.array([-1, 0]), rest, rot, np.zeros((T, 3), np.float32)),
                        list(range(T)), k=2, sigma=0.05)


def test_view_headings_are_the_camera_axis_in_the_turning_body_frame():
    yaw = np.radians([0.0, 30.0, -75.0, 120.0]).astype(np.float32)
    warp = _turning_warp(yaw)
    target = np.array([0.0, 0.0, 1.0])
    front = look_at_camera(np.array([0.0, -3.0, 1.0]), target, 8)  # looks along +Y
    side = look_at_camera(np.array([3.0, 0.0, 1.0]), target, 8)  # looks along -X
    cams = [front] * 4 + [side] * 4
    times = torch.tensor([0, 1, 2, 3] * 2)
    views = Views(cams, times, torch.zeros(8, 8, 8, 3), torch.zeros(8, 8, 8), torch.zeros(8, 3), torch.zeros(8, 64, 3))
    got = view_headings(warp, views).numpy()
    # closed form: the world axis (sin a, cos a) carried back by R_z(psi)^T is (sin(a + psi), cos(a + psi))
    want = np.concatenate([0.0 + yaw, -np.pi / 2 + yaw])
    np.testing.assert_allclose(np.angle(np.exp(1j * (got - want))), 0.0, atol=1e-5)


def test_heading_weights_give_every_sector_the_same_share():
    headings = torch.tensor([0.1] * 9 + [2.0] * 3 + [-2.5])
    w = heading_weights(headings, bins=12, balance=1.0)
    torch.testing.assert_close(w[:9].sum(), w[9:12].sum())
    torch.testing.assert_close(w[9:12].sum(), w[12])
    torch.testing.assert_close(heading_weights(headings, 12, 0.0), torch.ones(13))
    torch.testing.assert_close(heading_weights(headings, 1, 1.0), torch.full((13,), 1 / 13))  # one sector: uniform


def test_weighted_draws_favour_the_rare_views():
    fg = [torch.arange(20) for _ in range(8)]
    bg = [torch.arange(20, 30) for _ in range(8)]
    cfg = NeRF4DConfig(views_per_batch=2, rays=20)
    weights = torch.tensor([1.0] * 7 + [20.0])
    gen = torch.Generator().manual_seed(0)
    drawn = [sample_rays(fg, bg, cfg, gen, weights=weights)[0] for _ in range(400)]
    assert all(len(set(v.tolist())) == 2 for v in drawn)  # without replacement
    rare = np.mean([7 in v.tolist() for v in drawn])
    # P(view 7 among 2 drawn without replacement) = 20/27 + sum over the 7 others of (1/27) (20/26)
    assert abs(rare - (20 / 27 + 7 * (1 / 27) * (20 / 26))) < 0.06
    uniform = np.mean([7 in sample_rays(fg, bg, cfg, gen)[0].tolist() for _ in range(400)])
    assert abs(uniform - 2 / 8) < 0.06


@pytest.mark.parametrize("override, message", [
    ("heading_balance=-1", "nerf4d.heading_balance: -1.0 is not an exponent >= 0"),
    ("heading_bins=0", "nerf4d.heading_bins: 0 is not a count of heading sectors >= 1"),
    ("rays=0", "nerf4d.rays: 0 is not a count >= 1"),
    ("bg_fraction=1.5", "nerf4d.bg_fraction: 1.5 is not a share of the rays"),
])
def test_a_bad_value_is_a_one_line_error_at_composition(override, message):
    key, value = override.split("=")
    with pytest.raises(SmagaError, match=message):
        NeRF4DConfig(**{key: type(getattr(NeRF4DConfig(), key))(value)}).check()
    with pytest.raises(SmagaError, match=message):  # smaga.config.validate runs every stage config's check()
        compose([f"nerf4d.{override}"])


def test_uniform_view_draws_end_to_end(tmp_path):
    """`smaga nerf4d` and `smaga distill` with the views drawn uniformly (`heading_balance` 0, the former sampler;
    the default balanced draws run in every other ball test): the spinning ball's Gaussians sit on its sphere."""
    subject = make_spinning_ball(tmp_path)
    cfg = compose([f"paths.root={tmp_path}", "subject.name=ball", "profile=tiny", "nerf4d.heading_balance=0"])
    run_stage("nerf4d", cfg)
    run_stage("distill", cfg)
    g = read_ply(tmp_path / "data" / "canonical" / "ball" / "gaussians.ply")
    r = np.linalg.norm(g.means - ball_centre(subject), axis=1)
    assert len(g.means) >= 50 and np.median(np.abs(r - RADIUS)) < 0.05
