"""EWA projection of 3D Gaussians and spherical-harmonics colour, in torch ops (autograd gives the backward).

Both CPU backends use this; the tests hold it to gsplat 1.5.3's `_fully_fused_projection` and
`_spherical_harmonics`. Everything is elementwise on `[..., N]` component tensors, which on CPU is faster
than batched 3x3 matmuls (3-10x on 2 threads).
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import Tensor


class Projected(NamedTuple):
    """Screen-space Gaussians of C cameras."""

    means2d: Tensor  # [C, N, 2] pixel coordinates (OpenCV: pixel centres at +0.5)
    conics: Tensor  # [C, N, 3] upper triangle (a, b, c) of the inverse 2D covariance
    depths: Tensor  # [C, N] camera-space z
    radii: Tensor  # [C, N, 2] int32 screen-space extent in pixels; 0 = culled


def quat_to_rotmat(quats: Tensor) -> Tensor:
    """Rotation matrices `[N, 3, 3]` of quaternions `[N, 4]` (w x y z; normalised here)."""
    assert quats.dim() == 2 and quats.shape[1] == 4, quats.shape
    w, x, y, z = torch.nn.functional.normalize(quats, dim=-1).unbind(-1)
    rows = [
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
    ]  # fmt: skip
    return torch.stack(rows, dim=-1).reshape(-1, 3, 3)


def _world_covariance(quats: Tensor | None, scales: Tensor | None, covars: Tensor | None,
                      N: int) -> dict[tuple[int, int], Tensor]:  # fmt: skip
    """The 6 unique entries (i <= j) of each world covariance, [N] each: given, or (R S)(R S)^T."""
    if covars is not None:
        assert quats is None and scales is None, "covars replaces quats and scales: pass None for both"
        assert covars.shape == (N, 3, 3), covars.shape
        return {(i, j): covars[:, i, j] for i in range(3) for j in range(i, 3)}
    assert quats is not None and quats.shape == (N, 4), None if quats is None else quats.shape
    assert scales is not None and scales.shape == (N, 3), None if scales is None else scales.shape
    M = quat_to_rotmat(quats) * scales[:, None, :]  # [N, 3, 3]
    m = [[M[:, i, k] for k in range(3)] for i in range(3)]
    return {(i, j): m[i][0] * m[j][0] + m[i][1] * m[j][1] + m[i][2] * m[j][2] for i in range(3) for j in range(i, 3)}


def project(
    means: Tensor,  # [N, 3]
    quats: Tensor | None,  # [N, 4], None when covars is given
    scales: Tensor | None,  # [N, 3], None when covars is given
    viewmats: Tensor,  # [C, 4, 4]
    Ks: Tensor,  # [C, 3, 3]
    width: int,
    height: int,
    eps2d: float = 0.3,
    near_plane: float = 0.01,
    far_plane: float = 1e10,
    mode: str = "classic",
    covars: Tensor | None = None,  # [N, 3, 3]
) -> Projected:
    """Project world-space Gaussians into C pinhole cameras (EWA splatting).

    Args:
        means: centres `[N, 3]`; quats: rotations `[N, 4]` w x y z; scales: standard deviations `[N, 3]`.
        covars: world covariances `[N, 3, 3]` in place of quats and scales (gsplat's `covars`).
        viewmats: world-to-camera `[C, 4, 4]` (OpenCV axes); Ks: intrinsics `[C, 3, 3]` in pixels.
        eps2d: added to the 2D covariance diagonal; near_plane / far_plane: depth culling.
        mode: "classic" (gsplat) or "inria" (original 3DGS radius and Jacobian clamp).

    Returns: Projected(means2d `[C, N, 2]`, conics `[C, N, 3]`, depths `[C, N]`, radii `[C, N, 2]` int32).
    """
    N, C = means.shape[0], viewmats.shape[0]
    assert means.shape == (N, 3), means.shape
    assert viewmats.shape == (C, 4, 4), viewmats.shape
    assert Ks.shape == (C, 3, 3), Ks.shape
    assert mode in ("classic", "inria"), mode
    cov = _world_covariance(quats, scales, covars, N)
    W = [[viewmats[:, i, k, None] for k in range(3)] for i in range(3)]  # [C, 1] each
    x, y, z = means[None, :, 0], means[None, :, 1], means[None, :, 2]  # [1, N]
    tx, ty, tz = (W[i][0] * x + W[i][1] * y + W[i][2] * z + viewmats[:, i, 3, None] for i in range(3))  # [C, N]

    fx, fy = Ks[:, 0, 0, None], Ks[:, 1, 1, None]  # [C, 1]
    cx, cy = Ks[:, 0, 2, None], Ks[:, 1, 2, None]
    tan_fovx, tan_fovy = 0.5 * width / fx, 0.5 * height / fy
    if mode == "classic":  # gsplat: 0.3 tan(fov/2) beyond each image border
        lim_x_pos, lim_x_neg = (width - cx) / fx + 0.3 * tan_fovx, cx / fx + 0.3 * tan_fovx
        lim_y_pos, lim_y_neg = (height - cy) / fy + 0.3 * tan_fovy, cy / fy + 0.3 * tan_fovy
    else:  # inria: 1.3 tan(fov/2) about the optical axis
        lim_x_pos = lim_x_neg = 1.3 * tan_fovx
        lim_y_pos = lim_y_neg = 1.3 * tan_fovy
    # the Jacobian is evaluated at the clamped point, so huge off-screen Gaussians do not explode
    jx = tz * torch.clamp(tx / tz, min=-lim_x_neg, max=lim_x_pos)
    jy = tz * torch.clamp(ty / tz, min=-lim_y_neg, max=lim_y_pos)
    j00, j02 = fx / tz, -fx * jx / (tz * tz)
    j11, j12 = fy / tz, -fy * jy / (tz * tz)
    # T = J W (2 x 3): the image-plane Jacobian of world coordinates; cov2d = T Sigma T^T
    T0 = [j00 * W[0][k] + j02 * W[2][k] for k in range(3)]
    T1 = [j11 * W[1][k] + j12 * W[2][k] for k in range(3)]

    def sym(i: int, j: int) -> Tensor:
        return cov[(min(i, j), max(i, j))]

    S0 = [sym(k, 0) * T0[0] + sym(k, 1) * T0[1] + sym(k, 2) * T0[2] for k in range(3)]  # Sigma T0^T
    S1 = [sym(k, 0) * T1[0] + sym(k, 1) * T1[1] + sym(k, 2) * T1[2] for k in range(3)]
    a = T0[0] * S0[0] + T0[1] * S0[1] + T0[2] * S0[2] + eps2d
    b = T0[0] * S1[0] + T0[1] * S1[1] + T0[2] * S1[2]
    c = T1[0] * S1[0] + T1[1] * S1[1] + T1[2] * S1[2] + eps2d
    det = (a * c - b * b).clamp(min=1e-10)
    conics = torch.stack([c / det, -b / det, a / det], dim=-1)  # [C, N, 3]
    means2d = torch.stack([fx * tx / tz + cx, fy * ty / tz + cy], dim=-1)  # [C, N, 2]

    with torch.no_grad():
        if mode == "classic":
            radius = torch.stack([torch.ceil(3.33 * a.sqrt()), torch.ceil(3.33 * c.sqrt())], dim=-1)
        else:
            mid = 0.5 * (a + c)
            lam = mid + (mid * mid - det).clamp(min=0.1).sqrt()
            r = torch.ceil(3.0 * lam.sqrt())
            radius = torch.stack([r, r], dim=-1)
        valid = (det > 0) & (tz > near_plane) & (tz < far_plane)
        inside = (
            (means2d[..., 0] + radius[..., 0] > 0)
            & (means2d[..., 0] - radius[..., 0] < width)
            & (means2d[..., 1] + radius[..., 1] > 0)
            & (means2d[..., 1] - radius[..., 1] < height)
        )
        radii = torch.where((valid & inside)[..., None], radius, torch.zeros_like(radius)).int()
    return Projected(means2d, conics, tz, radii)


# Real SH basis constants (Sloan 2013, as in the 3DGS and gsplat code), degree 0..3.
_SH_C0 = 0.2820947917738781
_SH_C1 = 0.48860251190292
_SH_C2 = (1.092548430592079, 0.9461746957575601, 0.3153915652525201, 0.5462742152960395)
_SH_C3 = (0.5900435899266435, 1.445305721320277, 2.285228997322329, 0.4570457994644658,
          1.865881662950577, 1.119528997770346)  # fmt: skip


def sh_bases(degree: int, dirs: Tensor) -> Tensor:
    """Real SH basis values `[..., (degree+1)^2]` at unit directions `[..., 3]` (gsplat's order and signs)."""
    assert 0 <= degree <= 3, f"SH degree {degree} not in 0..3"
    assert dirs.shape[-1] == 3, dirs.shape
    x, y, z = dirs.unbind(-1)
    out = [torch.full_like(x, _SH_C0)]
    if degree >= 1:
        out += [-_SH_C1 * y, _SH_C1 * z, -_SH_C1 * x]
    if degree >= 2:
        z2, c1, s1 = z * z, x * x - y * y, 2 * x * y
        out += [_SH_C2[3] * s1, -_SH_C2[0] * z * y, _SH_C2[1] * z2 - _SH_C2[2], -_SH_C2[0] * z * x,
                _SH_C2[3] * c1]  # fmt: skip
    if degree >= 3:
        tc = -_SH_C3[2] * z2 + _SH_C3[3]
        c2, s2 = x * c1 - y * s1, x * s1 + y * c1
        out += [-_SH_C3[0] * s2, _SH_C3[1] * z * s1, tc * y, z * (_SH_C3[4] * z2 - _SH_C3[5]), tc * x,
                _SH_C3[1] * z * c1, -_SH_C3[0] * c2]  # fmt: skip
    return torch.stack(out, dim=-1)


def sh_to_rgb(
    sh: Tensor,  # [N, K, 3]
    means: Tensor,  # [N, 3]
    viewmats: Tensor,  # [C, 4, 4]
    degree: int,
) -> Tensor:
    """View-dependent colour `[C, N, 3]` = max(SH(dir) + 0.5, 0), dir from each camera centre to the mean."""
    N, K, C = sh.shape[0], sh.shape[1], viewmats.shape[0]
    assert sh.shape == (N, K, 3) and K >= (degree + 1) ** 2, f"sh {tuple(sh.shape)} for degree {degree}"
    assert means.shape == (N, 3), means.shape
    campos = torch.linalg.inv(viewmats)[:, :3, 3]  # [C, 3]
    dirs = torch.nn.functional.normalize(means[None] - campos[:, None], dim=-1)  # [C, N, 3]
    bases = sh_bases(degree, dirs)  # [C, N, B]
    B = bases.shape[-1]
    return torch.clamp_min((bases[..., None] * sh[None, :, :B]).sum(-2) + 0.5, 0.0)
