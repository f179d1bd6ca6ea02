"""Posing Gaussians by linear blend skinning (3DGS-Avatar's rigid path).

    B_tj = G_tj G_cj^-1                bone transform canonical frame c -> frame t (G from forward_kinematics)
    A    = sum_j w_j B_tj              the blended 4x4 matrix of one Gaussian
    x'   = A [x; 1]
    cov' = A3 R S S^T R^T A3^T         A3 the upper-left 3x3 of A (not a rotation in general)

The renderer takes cov' as it is (`render(..., covars=)`, gsplat's `covars`): nothing factors it back
into a rotation and scales, whose gradient is infinite where two scales are equal.
"""

from __future__ import annotations

import numpy as np
import torch

from smaga.body.rotations import axis_angle_to_matrix
from smaga.body.skeleton import forward_kinematics
from smaga.io.subject import Poses

def bone_transforms(poses: Poses, frames: list[int] | np.ndarray, canonical: int) -> torch.Tensor:
    """Bone transforms from the canonical frame to each frame: [T, J, 4, 4] float32, B = G_t G_c^-1.

    Args:
        poses: the subject's poses.npz.
        frames: T global frame indices.
        canonical: global index of the canonical frame.
    """
    idx = np.asarray(list(frames) + [canonical], np.int64)
    rot = axis_angle_to_matrix(torch.as_tensor(poses.rotations[idx], dtype=torch.float64))
    transl = torch.as_tensor(poses.transl[idx], dtype=torch.float64)
    rest = torch.as_tensor(poses.rest_joints, dtype=torch.float64)
    _, G = forward_kinematics(poses.parents, rest, rot, transl)  # [T+1, J, 4, 4]
    B = G[:-1] @ torch.linalg.inv(G[-1])[None]
    return B.float()


def blend(weights: torch.Tensor, bones: torch.Tensor) -> torch.Tensor:
    """Blended per-Gaussian transforms: weights [N, J], bones [J, 4, 4] -> A [N, 4, 4] = sum_j w_j B_j."""
    N, J = weights.shape
    assert bones.shape == (J, 4, 4), f"bones {tuple(bones.shape)} != ({J}, 4, 4)"
    return (weights @ bones.reshape(J, 16)).reshape(N, 4, 4)


def pose_gaussians(
    means: torch.Tensor, rotmats: torch.Tensor, scales: torch.Tensor, A: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Posed centres and covariances of canonical Gaussians.

    Args:
        means: [N, 3] canonical centres x.
        rotmats: [N, 3, 3] canonical rotations R.
        scales: [N, 3] standard deviations S (not log).
        A: [N, 4, 4] blended transforms.
    Returns:
        means [N, 3] = A [x; 1], covariances [N, 3, 3] = A3 R S S^T R^T A3^T.
    """
    N = means.shape[0]
    assert means.shape == (N, 3), f"means {tuple(means.shape)} != [N, 3]"
    assert rotmats.shape == (N, 3, 3), f"rotmats {tuple(rotmats.shape)} != ({N}, 3, 3)"
    assert scales.shape == (N, 3), f"scales {tuple(scales.shape)} != ({N}, 3)"
    assert A.shape == (N, 4, 4), f"A {tuple(A.shape)} != ({N}, 4, 4)"
    A3 = A[:, :3, :3]
    posed = (A3 @ means[:, :, None])[:, :, 0] + A[:, :3, 3]
    M = A3 @ (rotmats * scales[:, None, :])  # A R S: scaling the columns of R is R diag(S)
    return posed, M @ M.transpose(1, 2)
