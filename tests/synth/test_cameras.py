"""Orbit rig, auto-framing and projection of the synthetic benchmark cameras."""

from __future__ import annotations

import numpy as np
import pytest

from smaga.errors import SmagaError
from smaga.synth.cameras import follow_cameras, frame_cameras, look_at, orbit_cameras, project


def _centre(cam) -> np.ndarray:
    R, t = cam.w2c[:3, :3], cam.w2c[:3, 3]
    return -R.T @ t


def test_orbit_layout_and_orientation():
    target = np.array([0.1, 0.2, 1.0])
    cams = orbit_cameras(target, 3.0, 1.5, [0, 90, 180, 270], 40.0, (64, 48))
    assert list(cams) == ["cam00", "cam01", "cam02", "cam03"]
    expected = {"cam00": [0.1, -2.8, 1.5], "cam01": [3.1, 0.2, 1.5], "cam02": [0.1, 3.2, 1.5],
                "cam03": [-2.9, 0.2, 1.5]}
    for name, cam in cams.items():
        assert (cam.width, cam.height) == (64, 48)
        np.testing.assert_allclose(_centre(cam), expected[name], atol=1e-12)
        R = cam.w2c[:3, :3]
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        px, depth = project(target[None], cam)
        np.testing.assert_allclose(px[0], [32.0, 24.0], atol=1e-9)  # target on the optical axis
        assert depth[0] > 0
    # cam00 sits in front of the body (-Y) looking +Y: world +X is image right, world +Z is image up.
    cam = cams["cam00"]
    px, _ = project(np.array([target + [0.2, 0, 0], target + [0, 0, 0.2]]), cam)
    assert px[0, 0] > 32 and abs(px[0, 1] - 24) < 1e-9
    assert px[1, 1] < 24
    assert cam.w2c[2, :3] @ [0, 1, 0] > 0.9  # the optical axis points along +Y (slightly down)


def test_project_matches_hand_k_r_t():
    rng = np.random.default_rng(3)
    w2c = look_at(np.array([1.3, -2.2, 0.7]), np.array([-0.1, 0.3, 1.1]))
    cam = orbit_cameras(np.zeros(3), 1.0, 0.5, [0], 50.0, 40)["cam00"]
    cam.w2c = w2c
    pts = rng.uniform(-0.5, 0.5, (20, 3)) + [-0.1, 0.3, 1.1]
    px, depth = project(pts, cam)
    for p, uv, d in zip(pts, px, depth):
        h = cam.K @ (w2c[:3, :3] @ p + w2c[:3, 3])  # K [R | t] [p; 1], written out by hand
        np.testing.assert_allclose(uv, h[:2] / h[2], rtol=1e-12)
        assert d == pytest.approx(h[2])
    # Pixel-centre convention: a point on the optical axis lands on the principal point W/2, H/2.
    K = cam.K
    assert (K[0, 2], K[1, 2]) == (20.0, 20.0)
    assert K[0, 0] == pytest.approx(20.0 / np.tan(np.radians(25.0)))


@pytest.mark.parametrize("n_views,margin,elevation", [(1, 0.0, 0.0), (4, 0.1, 5.0), (3, 0.2, -10.0)])
def test_frame_cameras_keeps_points_inside_tightly(n_views, margin, elevation):
    rng = np.random.default_rng(n_views)
    pts = rng.normal(size=(500, 3)) * [0.3, 0.15, 0.6] + [0.5, -0.2, 1.0]
    cams = frame_cameras(pts, n_views, (96, 64), margin, elevation_deg=elevation)
    assert len(cams) == n_views
    slack = []
    for cam in cams.values():
        px, depth = project(pts, cam)
        assert (depth > 0).all()
        lo = np.array([margin * cam.width, margin * cam.height])
        hi = np.array([(1 - margin) * cam.width, (1 - margin) * cam.height])
        assert (px >= lo - 1e-6).all() and (px <= hi + 1e-6).all()
        slack.append(min((px - lo).min(), (hi - px).min()))
    # Tight, not merely inside: in every view some point touches the margin (each camera has its own distance;
    # a far-away camera would fail).
    assert max(slack) < 1e-3


def test_frame_cameras_azimuths_and_front_camera():
    pts = np.random.default_rng(0).uniform(-0.3, 0.3, (100, 3)) + [0, 0, 1.0]
    cams = frame_cameras(pts, 4, 32, 0.1, elevation_deg=0.0)
    centre = 0.5 * (pts.min(0) + pts.max(0))
    for k, cam in enumerate(cams.values()):
        d = _centre(cam) - centre
        az = np.degrees(np.arctan2(d[0], -d[1])) % 360
        assert az == pytest.approx(90.0 * k, abs=1e-9)
        assert d[2] == pytest.approx(0.0, abs=1e-9)


def _crouching_cloud(T: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """Two point sets over T frames: a body that shrinks to 40 % of its height and drifts sideways."""
    rng = np.random.default_rng(7)
    base = rng.uniform(-1, 1, (300, 3)) * [0.25, 0.15, 0.9] + [0, 0, 0.9]
    frames = []
    for t, k in enumerate(np.linspace(1.0, 0.4, T)):
        frames.append(base * [1, 1, k] + [0.3 * t / T, 0, 0])
    frames = np.stack(frames)
    return frames[:, :200], frames[:, 200:]


@pytest.mark.parametrize("size,margin", [((64, 64), 0.06), ((96, 64), 0.1), ((48, 80), 0.0)])
def test_follow_cameras_crop_every_frame_to_the_subject(size, margin):
    body, garment = _crouching_cloud()
    pts_all = np.concatenate([body, garment], axis=1)
    fixed = frame_cameras(pts_all.reshape(-1, 3), 3, size, margin=0.05)
    cams = follow_cameras(fixed, [body, garment], margin)
    W, H = size
    for name, cam in cams.items():
        assert cam.K_frames.shape == (len(body), 3, 3)
        np.testing.assert_array_equal(cam.K, fixed[name].K)  # the fixed camera stays the camera's K
        for t in range(len(body)):
            view = cam.at(t)
            np.testing.assert_array_equal(view.w2c, fixed[name].w2c)
            px, _ = project(pts_all[t], view)
            lo, hi = px.min(0), px.max(0)
            # the box is centred and fits with the margin, touching it on one side (the largest zoom that fits)
            np.testing.assert_allclose(0.5 * (lo + hi), [W / 2, H / 2], atol=1e-9)
            fill = (hi - lo) / np.array([W, H])
            assert (fill <= 1 - 2 * margin + 1e-9).all() and fill.max() == pytest.approx(1 - 2 * margin)
            # a crop of the fixed view: the same projection, scaled about the box centre (an independent oracle)
            q, _ = project(pts_all[t], fixed[name])
            s = view.K[0, 0] / fixed[name].K[0, 0]
            qc = 0.5 * (q.min(0) + q.max(0))
            np.testing.assert_allclose(px, s * (q - qc) + [W / 2, H / 2], atol=1e-9)
    # the crouch is zoomed in, not left small: the zoom grows as the cloud shrinks
    zoom = cams["cam00"].K_frames[:, 0, 0]
    assert (np.diff(zoom) > 0).all()


def test_camera_input_errors():
    pts = np.zeros((4, 3))
    with pytest.raises(SmagaError):
        frame_cameras(pts, 2, 32, margin=0.5)
    with pytest.raises(SmagaError):
        frame_cameras(np.zeros((0, 3)), 2, 32)
    with pytest.raises(SmagaError):
        frame_cameras(np.full((3, 3), np.nan), 2, 32)
    with pytest.raises(SmagaError):
        orbit_cameras(np.zeros(3), 2.0, 0.0, [], 40.0, 32)
    with pytest.raises(SmagaError):
        orbit_cameras(np.zeros(3), 2.0, 0.0, [0], 0.0, 32)
    with pytest.raises(SmagaError):
        orbit_cameras(np.zeros(3), 2.0, 0.0, [0], 40.0, 0)
    with pytest.raises(SmagaError):
        look_at(np.array([0, 0, 2.0]), np.zeros(3))  # straight down: undefined roll
    body, garment = _crouching_cloud()
    fixed = frame_cameras(np.concatenate([body, garment], axis=1).reshape(-1, 3), 1, 32)
    with pytest.raises(SmagaError):
        follow_cameras(fixed, [body, garment], margin=0.5)
    with pytest.raises(SmagaError, match="behind the camera"):
        behind = _centre(fixed["cam00"]) - fixed["cam00"].w2c[2, :3]  # a metre behind, on the optical axis
        follow_cameras(fixed, [np.broadcast_to(behind, body.shape)], margin=0.1)
    with pytest.raises(SmagaError, match="frame 5 outside"):
        follow_cameras(fixed, [body], 0.1)["cam00"].at(5)
    with pytest.raises(AssertionError):
        project(np.zeros((3, 2)), orbit_cameras(np.zeros(3), 2.0, 0.0, [0], 40.0, 32)["cam00"])
