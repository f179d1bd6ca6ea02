"""Training rays of the 4D NeRF: pixel steps and sub-pixel jitter against projection and a pixel-area oracle; the
views of a batch, drawn uniformly or balanced by heading, against closed forms."""

import numpy as np
import pytest
import torch

from smaga.cli import run_stage
from smaga.config import compose
from smaga.errors import SmagaError
from smaga.io.ply import read_ply
from smaga.io.subject import Poses
from smaga.nerf4d.config import NeRF4DConfig
from smaga.nerf4d.hull import project
from smaga.nerf4d.train import (
    Views,
    heading_weights,
    jitter_dirs,
    pixel_dirs,
    pixel_steps,
    sample_rays,
    time_window,
    train,
    view_headings,
)
from smaga.nerf4d.warp import SkeletonWarp
from tests.conftest import look_at_camera
from tests.nerf4d.ball import RADIUS, ball_centre, make_spinning_ball

SIZE = 16


def _cam():
    return look_at_camera(np.array([0.4, -3.0, 1.2]), np.array([0.0, 0.0, 1.0]), SIZE)


def test_pixel_steps_are_the_direction_change_to_the_next_pixel():
    cam = _cam()
    _, d = pixel_dirs(cam)
    d = d.reshape(SIZE, SIZE, 3)
    steps = pixel_steps(cam)
    torch.testing.assert_close(d[:, 1:] - d[:, :-1], steps[0].expand(SIZE, SIZE - 1, 3), atol=1e-6, rtol=0)
    torch.testing.assert_close(d[1:] - d[:-1], steps[1].expand(SIZE - 1, SIZE, 3), atol=1e-6, rtol=0)


def test_jittered_rays_stay_in_their_pixel_and_fill_it():
    cam = _cam()
    o, d = pixel_dirs(cam)
    pix = torch.tensor([[0, 37, 255]]).repeat_interleave(4000, 1)  # [1, R]: three pixels, many rays each
    dj = jitter_dirs(d[pix], pixel_steps(cam)[None], torch.Generator().manual_seed(0))
    uv, z = project(o + 2.0 * dj[0], cam)
    torch.testing.assert_close(z, torch.full_like(z, 2.0), atol=1e-5, rtol=0)  # camera depth is unchanged
    corner = torch.stack([pix[0] % SIZE, pix[0] // SIZE], 1).float()
    frac = uv - corner
    assert frac.min() >= -1e-4 and frac.max() <= 1 + 1e-4  # inside the pixel
    assert frac.min() < 0.01 and frac.max() > 0.99  # ... and all over it
    torch.testing.assert_close(frac.mean(0), torch.tensor([0.5, 0.5]), atol=0.02, rtol=0)


def test_jittered_hits_of_a_ball_average_to_its_pixel_coverage():
    # A ball on the optical axis projects to a circle of radius f R / sqrt(D^2 - R^2) (its tangent cone); the
    # share of a pixel's area inside it, from a fine grid on the image plane, is what the anti-aliased mask holds.
    eye, centre, radius = np.array([0.0, -3.0, 1.0]), np.array([0.0, 0.0, 1.0]), 0.5
    cam = look_at_camera(eye, centre, SIZE)
    r_px = cam.K[0, 0] * radius / np.sqrt(9.0 - radius**2)
    fine = (np.arange(64) + 0.5) / 64
    o, d = pixel_dirs(cam)
    steps = pixel_steps(cam)[None]
    gen = torch.Generator().manual_seed(1)
    checked = 0
    for v in range(SIZE // 2, SIZE):
        for u in range(SIZE // 2, SIZE):
            gu, gv = np.meshgrid(u + fine, v + fine)
            area = float(((gu - SIZE / 2) ** 2 + (gv - SIZE / 2) ** 2 < r_px**2).mean())
            if not 0.05 < area < 0.95:
                continue  # only the silhouette's partial pixels, where centre rays get 0 or 1
            dj = jitter_dirs(d[v * SIZE + u].expand(1, 20000, 3), steps, gen)[0].double()
            dj = dj / dj.norm(dim=1, keepdim=True)
            oc = torch.as_tensor(eye - centre)
            b = dj @ oc
            hits = (b * b - (oc @ oc - radius**2)) > 0
            assert abs(float(hits.double().mean()) - area) < 0.015, (u, v, area)
            checked += 1
    assert checked >= 4


def test_the_progressive_window_grows_from_the_canonical_frames_to_all():
    cfg = NeRF4DConfig()
    assert [time_window(cfg, f, 101) for f in (0.0, 0.5, 1.0)] == [100, 100, 100]  # off by default
    cfg = NeRF4DConfig(progressive_until=0.5, progressive_window=0.1)
    got = [time_window(cfg, f, 101) for f in (0.0, 0.25, 0.5, 0.8)]
    assert got == [10, 55, 100, 100]  # 10 % of the frames, halfway (55 %), all from progressive_until on
    assert time_window(NeRF4DConfig(progressive_until=0.5, progressive_window=0.0), 0.0, 101) == 1


def test_rays_are_drawn_only_from_allowed_views():
    fg = [torch.arange(20) for _ in range(8)]
    bg = [torch.arange(20, 30) for _ in range(8)]
    cfg = NeRF4DConfig(views_per_batch=6, rays=60)
    allowed = torch.tensor([True, False, True, True, False, False, False, True])
    gen = torch.Generator().manual_seed(0)
    seen = set()
    for _ in range(20):
        views, pix = sample_rays(fg, bg, cfg, gen, allowed)
        assert allowed[views].all() and pix.shape == (len(views), 60 // len(views))
        seen |= set(views.tolist())
    assert seen == {0, 2, 3, 7}
    views, _ = sample_rays(fg, bg, cfg, gen)
    assert len(views) == 6  # without a mask every view may be drawn


def test_a_bad_progressive_window_is_a_one_line_error():
    cfg = NeRF4DConfig(progressive_until=0.5, progressive_window=1.5)
    with pytest.raises(SmagaError, match="nerf4d.progressive_until=0.5, progressive_window=1.5: expected shares"):
        train(None, None, None, None, None, None, None, cfg, seed=0)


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


def test_a_bad_heading_balance_is_a_one_line_error():
    for cfg in (NeRF4DConfig(heading_balance=-1.0), NeRF4DConfig(heading_balance=1.0, heading_bins=0)):
        with pytest.raises(SmagaError, match="nerf4d.heading_balance=.*expected an exponent >= 0"):
            train(None, None, None, None, None, None, None, cfg, seed=0)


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
