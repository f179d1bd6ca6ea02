"""The pose-driven base motion of the nodes and the root frame the dynamics live in (docs/smad.md).

A node's driving position is linear blend skinning of its rest position by the skeleton,
x_drv_i(t) = sum_j W_ij G_j(t) x_rest_i, with no body mesh: W is initialised from the node's distance to the
bones. The dynamics integrate a residual r_i in the root frame, x_i = x_drv_i + R_0 r_i, so the network sees
the fictitious-force inputs (root angular velocity, root linear acceleration, gravity, the node's driving
acceleration) expressed in that frame and can make a skirt lag behind a spin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from smaga.body.rotations import axis_angle_to_matrix, matrix_to_axis_angle, matrix_to_quat, quat_multiply
from smaga.body.skeleton import forward_kinematics, skin

GRAVITY_DIR = (0.0, 0.0, -1.0)  # world is z up (docs/conventions.md)


@dataclass
class Driving:
    """Pose-derived quantities of one sequence, frames 0..T-1 (constants: no gradients)."""

    transforms: Tensor  # [T, J, 4, 4] G_j: rest-pose world points -> posed world points
    joint_quats: Tensor  # [T, J, 4] rotation of G_j (w x y z), sign-aligned with the root's
    root_rot: Tensor  # [T, 3, 3] rotation of G_0: root-frame axes in world
    root_trans: Tensor  # [T, 3] translation of G_0
    globals: Tensor  # [T, 9] omega (3, rad/s), root linear acceleration (3, m/s^2), gravity dir (3); root frame
    pose6d: Tensor  # [T, J, 6] first two columns of each local rotation; joint 0 zero (the root frame has it)
    dt: float

    @property
    def n_frames(self) -> int:
        return self.transforms.shape[0]


def _clamped(T: int, idx: np.ndarray | list[int]) -> Tensor:
    return torch.as_tensor(np.clip(np.asarray(idx), 0, T - 1), dtype=torch.long)


def second_difference(x: Tensor, dt: float) -> Tensor:
    """Central second difference along dim 0 with clamped ends (zero velocity before the first frame)."""
    T = x.shape[0]
    t = np.arange(T)
    return (x[_clamped(T, t + 1)] - 2 * x + x[_clamped(T, t - 1)]) / dt**2


def make_driving(parents: np.ndarray, rest_joints: np.ndarray, rotations: np.ndarray, transl: np.ndarray,
                 fps: float, dtype: torch.dtype = torch.float32, device: str | torch.device = "cpu") -> Driving:
    """Driving motion of one sequence.

    Args:
        parents: [J]; rest_joints: [J, 3]; rotations: [T, J, 3] local axis-angle (joint 0 = global orient);
        transl: [T, 3]; fps: frame rate (dt = 1 / fps).
    """
    T, J = rotations.shape[0], len(parents)
    assert rotations.shape == (T, J, 3), f"rotations {rotations.shape} != ({T}, {J}, 3)"
    assert transl.shape == (T, 3) and T >= 1, f"transl {transl.shape} != ({T}, 3)"
    dt = 1.0 / fps
    local = axis_angle_to_matrix(torch.as_tensor(rotations, dtype=torch.float64))
    joints, G = forward_kinematics(parents, torch.as_tensor(rest_joints, dtype=torch.float64), local,
                                   torch.as_tensor(transl, dtype=torch.float64))
    R0, t0 = G[:, 0, :3, :3], G[:, 0, :3, 3]
    Rt = R0.transpose(1, 2)
    # omega: forward difference of the root orientation, in root axes (the last frame repeats the previous)
    nxt = _clamped(T, np.arange(1, T + 1))
    omega = matrix_to_axis_angle(Rt @ R0[nxt]) / dt
    if T > 1:
        omega[-1] = omega[-2]
    root_acc = (Rt @ second_difference(joints[:, 0], dt)[..., None])[..., 0]
    gravity = (Rt @ torch.tensor(GRAVITY_DIR, dtype=torch.float64)[:, None])[..., 0]
    q = matrix_to_quat(G[..., :3, :3])  # [T, J, 4]
    # q and -q are one rotation; blending needs them on one hemisphere, the root's
    q = torch.where((q * q[:, :1]).sum(-1, keepdim=True) < 0, -q, q)
    pose6d = local[..., :, :2].transpose(-1, -2).reshape(T, J, 6).clone()
    pose6d[:, 0] = 0.0
    cast = dict(dtype=dtype, device=device)
    return Driving(transforms=G.to(**cast), joint_quats=q.to(**cast), root_rot=R0.to(**cast),
                   root_trans=t0.to(**cast), globals=torch.cat([omega, root_acc, gravity], -1).to(**cast),
                   pose6d=pose6d.to(**cast), dt=dt)


def node_positions(x_rest: Tensor, weights: Tensor, drv: Driving, frames: Tensor) -> Tensor:
    """World driving positions x_drv [F, M, 3] of nodes x_rest [M, 3] with weights [M, J] at frames [F]."""
    return skin(x_rest, weights, drv.transforms[frames])


def to_root(x: Tensor, drv: Driving, frames: Tensor) -> Tensor:
    """World points x [F, M, 3] -> root-frame coordinates R_0^T (x - t_0) at frames [F]."""
    assert x.ndim == 3 and x.shape[0] == frames.shape[0], f"x {tuple(x.shape)} vs frames {tuple(frames.shape)}"
    return (x - drv.root_trans[frames][:, None]) @ drv.root_rot[frames]


def from_root(y: Tensor, drv: Driving, frame: int) -> Tensor:
    """Root-frame vectors y [M, 3] at one frame -> world directions R_0 y [M, 3]."""
    return y @ drv.root_rot[frame].T


def node_rotations(weights: Tensor, drv: Driving, frame: int, local_quats: Tensor) -> Tensor:
    """World rotations [M, 4]: the blended bone rotation (normalised quaternion blend) times local_quats [M, 4]."""
    blend = torch.nn.functional.normalize(weights @ drv.joint_quats[frame], dim=-1)
    return quat_multiply(blend, local_quats)


def rest_positions(x_canon: Tensor, weights: Tensor, drv: Driving, frame: int) -> Tensor:
    """Undo the blended transform of the canonical frame: x_rest [M, 3] with skin(x_rest) = x_canon.

    Canonical space is the world of the first training frame (docs/conventions.md); when that frame is not the
    identity pose the nodes must be carried back to the skeleton's rest pose before skinning.
    """
    A = torch.einsum("mj,jab->mab", weights, drv.transforms[frame])  # [M, 4, 4]
    return torch.linalg.solve(A[:, :3, :3], (x_canon - A[:, :3, 3])[..., None])[..., 0]
