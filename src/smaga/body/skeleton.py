"""Forward kinematics and linear blend skinning (torch, any float dtype, differentiable).

Convention (SMPL-style, shared by every rig in smaga): every joint's rest frame is world-aligned (identity
orientation at its rest position h_j), so a local rotation L_j is expressed in world axes of the rest pose and
rotates joint j's descendants about h_j. The posed transform of joint j, mapping rest-pose world points to
posed world points, is

    G_root = [L_root | h_root + transl - L_root h_root]
    G_j    = G_parent(j) [L_j | h_j - L_j h_j]

so G_j = FK_j inv(Rest_j) with FK_j = G_j [I | h_j] the joint's posed world pose. An identity pose with
transl = 0 gives G_j = I: the rest pose.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

# Frames per skinning batch: bounds the [T, V, 3, 4] blended-transform buffer (about 10 MB per frame chunk
# for 14k vertices in float32), so long clips do not allocate gigabytes at once.
_SKIN_CHUNK = 16


def check_parents(parents: Sequence[int] | np.ndarray | torch.Tensor) -> list[int]:
    """The parent list as ints; the root (index 0) has -1 and every parent precedes its child."""
    p = [int(x) for x in (parents.tolist() if hasattr(parents, "tolist") else parents)]
    assert p and p[0] == -1, f"parents[0] must be -1 (the root), got {p[:1]}"
    bad = [j for j in range(1, len(p)) if not 0 <= p[j] < j]
    assert not bad, f"parents must precede their children; joints {bad} break this"
    return p


def forward_kinematics(
    parents: Sequence[int] | np.ndarray | torch.Tensor,
    rest_joints: torch.Tensor,
    local_rot: torch.Tensor,
    transl: torch.Tensor,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Posed joints and skinning transforms of a skeleton.

    Args:
        parents: [J] parent index of each joint, -1 for the root (joint 0), parents before children.
        rest_joints: [J, 3] rest-pose joint positions (world).
        local_rot: [T, J, 3, 3] local rotations in world-aligned rest axes (joint 0 = global orientation).
        transl: [T, 3] root translation: the posed root joint is rest_joints[0] + transl.
    Returns:
        joints: [T, J, 3] posed joint positions.
        transforms: [T, J, 4, 4] G_j mapping rest-pose world points to posed world points.
    """
    p = check_parents(parents)
    J = len(p)
    assert rest_joints.shape == (J, 3), f"rest_joints {tuple(rest_joints.shape)} != ({J}, 3)"
    assert local_rot.ndim == 4 and local_rot.shape[1:] == (J, 3, 3), (
        f"local_rot {tuple(local_rot.shape)} != [T, {J}, 3, 3]"
    )
    T = local_rot.shape[0]
    assert transl.shape == (T, 3), f"transl {tuple(transl.shape)} != ({T}, 3)"
    h = rest_joints.to(local_rot.dtype)
    transl = transl.to(local_rot.dtype)

    rots: list[torch.Tensor] = []  # [T, 3, 3] rotation part of G_j
    trans: list[torch.Tensor] = []  # [T, 3] translation part of G_j
    for j in range(J):
        L = local_rot[:, j]
        # t_local = h_j - L_j h_j: the rotation about h_j rather than about the origin.
        t_local = h[j] - L @ h[j]
        if p[j] < 0:
            rots.append(L)
            trans.append(t_local + transl)
        else:
            Rp, tp = rots[p[j]], trans[p[j]]
            rots.append(Rp @ L)
            trans.append((Rp @ t_local[..., None])[..., 0] + tp)
    R = torch.stack(rots, 1)
    t = torch.stack(trans, 1)
    joints = (R @ h[None, :, :, None])[..., 0] + t
    bottom = torch.zeros(T, J, 1, 4, dtype=R.dtype, device=R.device)
    bottom[..., 3] = 1.0
    transforms = torch.cat([torch.cat([R, t[..., None]], -1), bottom], -2)
    return joints, transforms


def skin(rest_vertices: torch.Tensor, weights: torch.Tensor, transforms: torch.Tensor) -> torch.Tensor:
    """Linear blend skinning: v_t = sum_j w_vj G_tj v.

    Args:
        rest_vertices: [V, 3] rest-pose vertices (world).
        weights: [V, J] skinning weights (rows sum to 1).
        transforms: [T, J, 4, 4] from `forward_kinematics`.
    Returns:
        [T, V, 3] posed vertices.
    """
    assert rest_vertices.ndim == 2 and rest_vertices.shape[1] == 3, (
        f"rest_vertices {tuple(rest_vertices.shape)} != [V, 3]"
    )
    V = rest_vertices.shape[0]
    assert weights.ndim == 2 and weights.shape[0] == V, f"weights {tuple(weights.shape)} != [{V}, J]"
    J = weights.shape[1]
    assert transforms.ndim == 4 and transforms.shape[1:] == (J, 4, 4), (
        f"transforms {tuple(transforms.shape)} != [T, {J}, 4, 4]"
    )
    dtype = transforms.dtype
    w, v = weights.to(dtype), rest_vertices.to(dtype)
    out = []
    for s in range(0, transforms.shape[0], _SKIN_CHUNK):
        blend = torch.einsum("vj,tjik->tvik", w, transforms[s : s + _SKIN_CHUNK, :, :3, :])  # [t, V, 3, 4]
        out.append((blend[..., :3] @ v[None, :, :, None])[..., 0] + blend[..., 3])
    if not out:
        return torch.zeros(0, V, 3, dtype=dtype, device=transforms.device)
    return torch.cat(out, 0)
