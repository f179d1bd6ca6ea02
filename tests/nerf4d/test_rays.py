"""Training rays of the 4D NeRF: pixel steps and sub-pixel jitter against projection and a pixel-area oracle."""

import numpy as np
import pytest
import torch

from smaga.errors import SmagaError
from smaga.nerf4d.config import NeRF4DConfig
from smaga.nerf4d.hull import project
from smaga.nerf4d.train import jitter_dirs, pixel_dirs, pixel_steps, sample_rays, time_window, train
from tests.conftest import look_at_camera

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
