"""The camera path of an animation: an orbit about the subject, and a camera that keeps it framed."""

from __future__ import annotations

import numpy as np
import pytest

from smaga.animate.cameras import CameraPath, frame_cloud
from smaga.errors import SmagaError
from smaga.synth.cameras import project
from tests.helpers import make_ball_subject


@pytest.fixture(scope="module")
def subjects(tmp_path_factory):
    root = tmp_path_factory.mktemp("cams")
    from smaga.io.subject import PreparedSubject

    fixed = PreparedSubject(make_ball_subject(root / "fixed", size=32))
    follow = PreparedSubject(make_ball_subject(root / "follow", size=32, follow=True))
    return fixed, follow


def _centre(cam) -> np.ndarray:
    return -cam.w2c[:3, :3].T @ cam.w2c[:3, 3]


def test_orbit_turns_once_about_the_subject_and_keeps_it_framed(subjects):
    _, subject = subjects
    cloud = np.random.default_rng(0).normal(scale=0.2, size=(200, 3)) + [0.1, -0.2, 0.9]
    path = CameraPath(subject, "orbit", 8, margin=0.1)
    cams = [path.at(k, cloud) for k in range(8)]
    pivot = 0.5 * (cloud.min(0) + cloud.max(0))
    radii = [np.linalg.norm((_centre(c) - pivot)[:2]) for c in cams]
    np.testing.assert_allclose(radii, radii[0], rtol=1e-9)
    np.testing.assert_allclose(_centre(cams[0]), _centre(path.fixed), atol=1e-9)  # frame 0 is the camera itself
    np.testing.assert_allclose(_centre(cams[4])[:2] - pivot[:2], -(_centre(cams[0])[:2] - pivot[:2]), atol=1e-9)
    for c in cams:  # every point inside the margins: the crop of follow_cameras
        uv, depth = project(cloud, c)
        assert (depth > 0).all()
        assert uv.min() >= 0.1 * 32 - 1e-6 and uv.max() <= 0.9 * 32 + 1e-6


def test_a_fixed_camera_stays_fixed_and_an_unknown_one_is_named(subjects):
    fixed, _ = subjects
    path = CameraPath(fixed, "cam00", 3, margin=0.1)
    assert not path.follows
    cam = path.at(2, np.zeros((4, 3)))
    np.testing.assert_array_equal(cam.K, fixed.cameras()["cam00"].K)
    with pytest.raises(SmagaError, match="'cam09' is not a camera of .*cameras.json"):
        CameraPath(fixed, "cam09", 3, margin=0.1)


def test_the_cloud_skips_transparent_gaussians():
    means = [np.array([[0.0, 0, 0], [5.0, 5, 5]])]
    np.testing.assert_array_equal(frame_cloud(means, [np.array([0.9, 0.01])]), [[0.0, 0, 0]])
    with pytest.raises(SmagaError, match="not finite"):
        frame_cloud([np.full((2, 3), np.nan)], [np.ones(2)])
