"""Rotation conversions on torch tensors: axis-angle <-> matrix <-> quaternion (w x y z), and slerp.

roma does the numerics; it stores quaternions as x y z w, so this module is the one place that converts to the
project's w x y z convention. All functions keep the input dtype and broadcast over leading dimensions.
"""

from __future__ import annotations

import roma
import torch


def _check_last(x: torch.Tensor, shape: tuple[int, ...], name: str) -> None:
    assert x.shape[x.ndim - len(shape) :] == shape, f"{name} {tuple(x.shape)} != [..., {', '.join(map(str, shape))}]"


def axis_angle_to_matrix(aa: torch.Tensor) -> torch.Tensor:
    """aa [..., 3] (axis * angle, radians) -> R [..., 3, 3]."""
    _check_last(aa, (3,), "axis-angle")
    return roma.rotvec_to_rotmat(aa)


def matrix_to_axis_angle(R: torch.Tensor) -> torch.Tensor:
    """R [..., 3, 3] -> aa [..., 3] with angle in [0, pi]."""
    _check_last(R, (3, 3), "rotation matrix")
    return roma.rotmat_to_rotvec(R)


def quat_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """q [..., 4] (w x y z; normalised here) -> R [..., 3, 3]."""
    _check_last(q, (4,), "quaternion")
    return roma.unitquat_to_rotmat(roma.quat_normalize(roma.quat_wxyz_to_xyzw(q)))


def matrix_to_quat(R: torch.Tensor) -> torch.Tensor:
    """R [..., 3, 3] -> q [..., 4] (w x y z, w >= 0 so the result is unique)."""
    _check_last(R, (3, 3), "rotation matrix")
    return _canonical(roma.quat_xyzw_to_wxyz(roma.rotmat_to_unitquat(R)))


def axis_angle_to_quat(aa: torch.Tensor) -> torch.Tensor:
    """aa [..., 3] -> q [..., 4] (w x y z, w >= 0)."""
    _check_last(aa, (3,), "axis-angle")
    return _canonical(roma.quat_xyzw_to_wxyz(roma.rotvec_to_unitquat(aa)))


def quat_to_axis_angle(q: torch.Tensor) -> torch.Tensor:
    """q [..., 4] (w x y z; normalised here) -> aa [..., 3] with angle in [0, pi]."""
    _check_last(q, (4,), "quaternion")
    return roma.unitquat_to_rotvec(roma.quat_normalize(roma.quat_wxyz_to_xyzw(_canonical(q))))


def quat_multiply(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product a * b of [..., 4] quaternions (w x y z): rotate by b, then by a."""
    _check_last(a, (4,), "quaternion a")
    _check_last(b, (4,), "quaternion b")
    return roma.quat_xyzw_to_wxyz(roma.quat_product(roma.quat_wxyz_to_xyzw(a), roma.quat_wxyz_to_xyzw(b)))


def quat_slerp(q0: torch.Tensor, q1: torch.Tensor, t: torch.Tensor | float) -> torch.Tensor:
    """Spherical interpolation along the shortest arc.

    Args:
        q0, q1: [..., 4] unit quaternions (w x y z).
        t: scalar or [...] weights (0 -> q0, 1 -> q1); a per-element t lets one call blend many frames.
    Returns:
        [..., 4] unit quaternions (w x y z, w >= 0).
    """
    _check_last(q0, (4,), "quaternion q0")
    assert q0.shape == q1.shape, f"q0 {tuple(q0.shape)} != q1 {tuple(q1.shape)}"
    t = torch.as_tensor(t, dtype=q0.dtype, device=q0.device)
    assert t.ndim == 0 or t.shape == q0.shape[:-1], f"t {tuple(t.shape)} != [] or {tuple(q0.shape[:-1])}"
    # q0 * exp(t log(q0^-1 q1)): the relative rotation's axis-angle scales linearly with t, which is slerp;
    # _canonical picks the hemisphere with w >= 0, i.e. the shortest arc.
    conj = q0 * torch.tensor([1.0, -1.0, -1.0, -1.0], dtype=q0.dtype, device=q0.device)
    rel = quat_to_axis_angle(quat_multiply(conj, q1))
    return _canonical(quat_multiply(q0, axis_angle_to_quat(rel * t[..., None])))


def matrix_slerp(R0: torch.Tensor, R1: torch.Tensor, t: torch.Tensor | float) -> torch.Tensor:
    """Slerp of rotation matrices: R0, R1 [..., 3, 3], t scalar or [...] -> [..., 3, 3]."""
    return quat_to_matrix(quat_slerp(matrix_to_quat(R0), matrix_to_quat(R1), t))


def _canonical(q: torch.Tensor) -> torch.Tensor:
    """q and -q are the same rotation; choose w >= 0."""
    return torch.where(q[..., :1] < 0, -q, q)
