import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation, Slerp

from smaga.body.rotations import (
    axis_angle_to_matrix,
    axis_angle_to_quat,
    matrix_slerp,
    matrix_to_axis_angle,
    matrix_to_quat,
    quat_multiply,
    quat_slerp,
    quat_to_axis_angle,
    quat_to_matrix,
)


@pytest.fixture
def rotvecs():
    rng = np.random.default_rng(0)
    aa = rng.normal(size=(64, 3))
    aa *= (rng.uniform(0, np.pi, size=64) / np.linalg.norm(aa, axis=1))[:, None]
    aa[0] = 0.0  # identity
    aa[1] = [np.pi - 1e-4, 0, 0]  # near the half-turn where log maps get fragile
    return aa


def _wxyz(r: Rotation) -> np.ndarray:
    q = r.as_quat()[:, [3, 0, 1, 2]]
    return np.where(q[:, :1] < 0, -q, q)


def test_matrix_and_axis_angle_match_scipy(rotvecs):
    ref = Rotation.from_rotvec(rotvecs)
    R = axis_angle_to_matrix(torch.from_numpy(rotvecs)).numpy()
    np.testing.assert_allclose(R, ref.as_matrix(), atol=1e-10)
    back = matrix_to_axis_angle(torch.from_numpy(ref.as_matrix())).numpy()
    np.testing.assert_allclose(back, rotvecs, atol=1e-6)


def test_quaternions_are_wxyz_like_scipy_scalar_first(rotvecs):
    ref = Rotation.from_rotvec(rotvecs)
    np.testing.assert_allclose(axis_angle_to_quat(torch.from_numpy(rotvecs)).numpy(), _wxyz(ref), atol=1e-10)
    np.testing.assert_allclose(matrix_to_quat(torch.from_numpy(ref.as_matrix())).numpy(), _wxyz(ref), atol=1e-8)
    q = torch.from_numpy(_wxyz(ref))
    np.testing.assert_allclose(quat_to_matrix(q).numpy(), ref.as_matrix(), atol=1e-10)
    np.testing.assert_allclose(quat_to_axis_angle(q).numpy(), rotvecs, atol=1e-6)
    # -q is the same rotation
    np.testing.assert_allclose(quat_to_matrix(-q).numpy(), ref.as_matrix(), atol=1e-10)


def test_quat_multiply_composes_like_scipy(rotvecs):
    a, b = Rotation.from_rotvec(rotvecs), Rotation.from_rotvec(rotvecs[::-1].copy())
    got = quat_multiply(torch.from_numpy(_wxyz(a)), torch.from_numpy(_wxyz(b)))
    np.testing.assert_allclose(quat_to_matrix(got).numpy(), (a * b).as_matrix(), atol=1e-10)


def test_slerp_matches_scipy():
    rng = np.random.default_rng(1)
    r0, r1 = Rotation.random(20, random_state=2), Rotation.random(20, random_state=3)
    t = rng.uniform(0, 1, size=20)
    ref = np.stack([Slerp([0, 1], Rotation.concatenate([r0[i], r1[i]]))(t[i]).as_matrix() for i in range(20)])
    got = quat_slerp(torch.from_numpy(_wxyz(r0)), torch.from_numpy(_wxyz(r1)), torch.from_numpy(t))
    np.testing.assert_allclose(quat_to_matrix(got).numpy(), ref, atol=1e-8)
    got_m = matrix_slerp(torch.from_numpy(r0.as_matrix()), torch.from_numpy(r1.as_matrix()), torch.from_numpy(t))
    np.testing.assert_allclose(got_m.numpy(), ref, atol=1e-8)


def test_shape_is_checked():
    with pytest.raises(AssertionError, match=r"axis-angle \(4, 4\)"):
        axis_angle_to_matrix(torch.zeros(4, 4))
