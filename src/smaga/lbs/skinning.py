"""Posing Gaussians by linear blend skinning (3DGS-Avatar's rigid path).

    B_tj = G_tj G_cj^-1                bone transform canonical frame c -> frame t (G from forward_kinematics)
    A    = sum_j w_j B_tj              the blended 4x4 matrix of one Gaussian
    x'   = A [x; 1]
    cov' = A3 R S S^T R^T A3^T         A3 the upper-left 3x3 of A (not a rotation in general)

The renderer takes a rotation and scales, so `covariance_to_quat_scale` factors cov' exactly by an
eigendecomposition whose backward is broadened (see `_SymEig`) so isotropic Gaussians get finite gradients.
"""

from __future__ import annotations

import numpy as np
import torch

from smaga.body.rotations import axis_angle_to_matrix, matrix_to_quat
from smaga.body.skeleton import forward_kinematics
from smaga.io.subject import Poses

# relative eigenvalue-gap broadening of the eigh backward: gaps below ~1e-3 of the eigenvalues' size are
# treated as this size; the rotation within a (nearly) degenerate plane barely changes the covariance, so the
# gradient lost there is negligible, while the exact 1/gap would be inf or NaN for isotropic Gaussians.
_EIG_BROADENING = 1e-3
# absolute floor of that width (m^2, a 1e-6 m standard deviation): keeps F finite when eigenvalues vanish
_EIG_FLOOR = 1e-12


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


class _SymEig(torch.autograd.Function):
    """Eigendecomposition of symmetric [N, 3, 3] matrices with a broadened backward.

    The exact backward is dA = V (diag(dL) + F o (V^T dV)) V^T with F_ij = 1 / (l_j - l_i); here
    F_ij = g / (g^2 + eps_ij^2), g = l_j - l_i, eps_ij = _EIG_BROADENING * (|l_i| + |l_j|), which equals
    the exact one when gaps are large and stays finite when two eigenvalues coincide.
    """

    @staticmethod
    def forward(ctx, cov: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:  # type: ignore[override]
        evals, evecs = torch.linalg.eigh(cov)
        ctx.save_for_backward(evals, evecs)
        return evals, evecs

    @staticmethod
    def backward(ctx, g_evals: torch.Tensor, g_evecs: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        evals, evecs = ctx.saved_tensors
        dtype = evals.dtype
        # float64: for tiny Gaussians eps^2 underflows float32 and 0 / 0 would poison the parameters
        evals, evecs, g_evals, g_evecs = (t.double() for t in (evals, evecs, g_evals, g_evecs))
        gap = evals[:, None, :] - evals[:, :, None]  # [N, 3, 3] l_j - l_i
        eps = _EIG_BROADENING * (evals.abs()[:, None, :] + evals.abs()[:, :, None]) + _EIG_FLOOR
        F = gap / (gap * gap + eps * eps)
        inner = F * (evecs.transpose(1, 2) @ g_evecs)
        inner = inner + torch.diag_embed(g_evals)
        grad = evecs @ inner @ evecs.transpose(1, 2)
        return (0.5 * (grad + grad.transpose(1, 2))).to(dtype)


def covariance_to_quat_scale(cov: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Factor SPD covariances [N, 3, 3] as R diag(s^2) R^T: quats [N, 4] (w x y z), scales [N, 3]."""
    assert cov.ndim == 3 and cov.shape[1:] == (3, 3), f"cov {tuple(cov.shape)} != [N, 3, 3]"
    evals, evecs = _SymEig.apply(cov)
    # eigh's eigenvectors may form a reflection; flipping one column gives the same covariance
    flip = torch.ones_like(evals)
    flip[:, 2] = torch.sign(torch.linalg.det(evecs.detach()))
    R = evecs * flip[:, None, :]
    return matrix_to_quat(R), evals.clamp_min(_EIG_FLOOR).sqrt()
