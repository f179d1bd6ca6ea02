import numpy as np
import pytest

from smaga.body import Motion, load_deepmimic, pose_body, resample, retarget, time_scale, with_rest_prefix
from smaga.errors import SmagaError


@pytest.fixture(scope="module")
def walk(body):
    return retarget(load_deepmimic("walk"), body)


def _spin_about_z(times: np.ndarray, rate: float) -> Motion:
    """One joint turning about z at `rate` rad/s (kept below pi so axis-angle is unambiguous) and moving in x."""
    rot = np.zeros((len(times), 1, 3))
    rot[:, 0, 2] = rate * times
    transl = np.stack([2.0 * times, np.zeros_like(times), np.zeros_like(times)], 1)
    return Motion(["Hips"], rot, transl, fps=10.0, times=times, name="toy")


def test_resample_at_same_fps_is_identity(walk):
    assert walk.is_uniform()
    same = resample(walk, walk.fps)
    np.testing.assert_array_equal(same.rotations, walk.rotations)
    np.testing.assert_array_equal(same.transl, walk.transl)


def test_resample_honours_non_uniform_times():
    times = np.array([0.0, 0.05, 0.3, 0.35, 0.7, 1.0])  # uneven durations, as in some DeepMimic clips
    m = resample(_spin_about_z(times, rate=2.0), fps=20.0)
    assert m.num_frames == 21 and m.is_uniform()
    t = np.arange(21) / 20.0
    # slerp between two rotations about z interpolates the angle linearly; translation is linear too
    np.testing.assert_allclose(m.rotations[:, 0, 2], 2.0 * t, atol=1e-5)
    np.testing.assert_allclose(m.rotations[:, 0, :2], 0.0, atol=1e-6)
    np.testing.assert_allclose(m.transl[:, 0], 2.0 * t, atol=1e-5)


def test_time_scale_speeds_up():
    m = _spin_about_z(np.arange(11) / 10.0, rate=1.0)
    fast = resample(time_scale(m, 2.0), fps=10.0)
    assert fast.duration == pytest.approx(0.5) and fast.num_frames == 6
    np.testing.assert_allclose(fast.rotations[:, 0, 2], np.arange(6) / 5.0, atol=1e-5)
    with pytest.raises(SmagaError, match="time scale must be positive"):
        time_scale(m, 0.0)


def test_rest_prefix_holds_rest_then_blends(body, walk):
    clip = resample(walk, 30.0).cut(12)
    m = with_rest_prefix(clip, settle_frames=5, blend_frames=4)
    assert m.num_frames == 5 + 4 + 12 and m.is_uniform()
    assert np.all(m.rotations[:5] == 0) and np.all(m.transl[:5] == 0)
    np.testing.assert_array_equal(m.rotations[9:], clip.rotations)
    posed = pose_body(body, m)
    np.testing.assert_allclose(posed.vertices[:5], np.broadcast_to(body.rest_vertices, (5,) + body.rest_vertices.shape),
                               atol=1e-6)  # fmt: skip
    # The blend moves monotonically from the rest pose to the clip's first pose.
    first = pose_body(body, clip.cut(1)).vertices[0]
    dist = [np.abs(posed.vertices[k] - first).max() for k in range(4, 10)]
    assert all(a > b for a, b in zip(dist, dist[1:])) and dist[-1] < 1e-5


def test_rest_prefix_needs_uniform_clip():
    m = _spin_about_z(np.array([0.0, 0.1, 0.5]), rate=1.0)
    with pytest.raises(SmagaError, match="resample first"):
        with_rest_prefix(m, 3, 2)


def test_remove_drift_keeps_accelerations_and_the_first_frame(walk):
    from smaga.body.motion import remove_drift

    still = remove_drift(walk)
    np.testing.assert_allclose(np.diff(still.transl, 2, axis=0), np.diff(walk.transl, 2, axis=0), atol=1e-5)
    np.testing.assert_allclose(still.transl[0], walk.transl[0], atol=1e-6)
    np.testing.assert_array_equal(still.rotations, walk.rotations)
    assert np.linalg.norm(walk.transl[-1, :2] - walk.transl[0, :2]) > 1.0  # the walk covers a metre
    velocity = np.polyfit(still.times, still.transl[:, :2], 1)[0]
    np.testing.assert_allclose(velocity, 0.0, atol=1e-5)
    assert np.abs(still.transl[:, 2] - walk.transl[:, 2]).max() == 0.0  # height untouched


def test_mirror_reflects_the_posed_joints_through_the_sagittal_plane(body, walk):
    from smaga.body.motion import mirror, mirror_partners

    partners = mirror_partners(body.joint_names)
    assert body.joint_names[partners[body.joint_names.index("LHipJoint")]] == "RHipJoint"
    assert partners[body.joint_names.index("Spine")] == body.joint_names.index("Spine")
    flip = np.array([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(body.rest_joints[partners] * flip, body.rest_joints, atol=2e-3)  # a symmetric rig
    clip = walk.cut(12)
    posed, mirrored = pose_body(body, clip), pose_body(body, mirror(clip))
    np.testing.assert_allclose(mirrored.joints, posed.joints[:, partners] * flip, atol=5e-3)
    twice = mirror(mirror(clip))
    np.testing.assert_allclose(twice.rotations, clip.rotations, atol=0)
    np.testing.assert_allclose(twice.transl, clip.transl, atol=0)


def test_mirror_names_a_joint_without_partner():
    from smaga.body.motion import mirror_partners

    with pytest.raises(SmagaError, match="'LeftEye' has no partner 'RightEye'"):
        mirror_partners(["Hips", "LeftEye"])
