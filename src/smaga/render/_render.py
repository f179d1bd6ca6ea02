"""The public `render` call: validation, projection, backend dispatch."""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import Tensor

from smaga.errors import SmagaError
from smaga.render import _backend, _projection, _torch_impl
from smaga.render.config import RenderConfig

ALPHA_MAX = {"classic": 0.999, "inria": 0.99}


class RenderOutput(NamedTuple):
    """What `render` returns; leading `C` is absent when a single camera ([4, 4] viewmat) was given."""

    image: Tensor  # [C, H, W, D] colour, composited over the background
    alpha: Tensor  # [C, H, W, 1] accumulated opacity, 1 - T_final
    depth: Tensor  # [C, H, W, 1] alpha-weighted camera z, sum_i w_i z_i (expected depth = depth / alpha)
    radii: Tensor  # [C, N, 2] int32 screen extent in pixels, 0 where culled
    means2d: Tensor  # [C, N, 2] projected centres (pixels)
    backend: str  # the backend that ran: cpp | torch | gsplat


def _choose_backend(cfg: RenderConfig, device: torch.device) -> str:
    name = cfg.backend
    if name == "auto":
        if device.type == "cuda" and _backend.gsplat_available():
            return "gsplat"
        if device.type == "cpu":
            return "cpp" if _backend.cpp_or_none() is not None else "torch"
        return "torch"
    if name == "cpp" and device.type != "cpu":
        raise _backend.BackendError(f"render.backend=cpp needs CPU tensors, got device {device}")
    if name == "gsplat" and (device.type != "cuda" or not _backend.gsplat_available()):
        raise _backend.BackendError(f"render.backend=gsplat needs gsplat and CUDA tensors, got device {device}")
    if name == "gsplat" and cfg.mode != "classic":
        raise _backend.BackendError(f"render.backend=gsplat supports mode=classic only, got {cfg.mode}")
    return name


def render(
    means: Tensor,  # [N, 3]
    quats: Tensor | None,  # [N, 4]; None with covars
    scales: Tensor | None,  # [N, 3]; None with covars
    opacities: Tensor,  # [N]
    colors: Tensor,  # [N, D] or SH [N, K, 3]
    viewmats: Tensor,  # [C, 4, 4] or [4, 4]
    Ks: Tensor,  # [C, 3, 3] or [3, 3]
    width: int,
    height: int,
    background: Tensor | None = None,  # [D] or [C, D]
    *,
    sh_degree: int | None = None,
    config: RenderConfig | None = None,
    covars: Tensor | None = None,  # [N, 3, 3]
) -> RenderOutput:
    """Splat N 3D Gaussians into C pinhole cameras; differentiable in every Gaussian input.

    Args:
        means: world-space centres `[N, 3]` (metres).
        quats: rotations `[N, 4]`, w x y z, need not be normalised.
        scales: standard deviations along the local axes `[N, 3]` (not log).
        opacities: in [0, 1] `[N]` (not logit).
        colors: per-Gaussian features `[N, D]` (any D >= 1, e.g. RGB), or with `sh_degree` set, SH
            coefficients `[N, K, 3]`, K >= (sh_degree + 1)^2, giving max(SH(view dir) + 0.5, 0) (3DGS).
        viewmats: world-to-camera matrices `[C, 4, 4]` (OpenCV axes: x right, y down, z forward).
        Ks: intrinsics `[C, 3, 3]` in pixels (pixel centres at +0.5).
        width, height: image size in pixels.
        background: colour behind the Gaussians `[D]` or `[C, D]`; black when None.
        sh_degree: SH degree 0..3 when `colors` holds SH coefficients.
        config: RenderConfig (backend, tile size, mode, eps2d, near/far); defaults when None.
        covars: world covariances `[N, 3, 3]` in place of quats and scales, which are then None (gsplat's
            `covars`): a skinned Gaussian's A R S S^T R^T A^T needs no factoring back into a rotation.

    Returns:
        RenderOutput(image `[C, H, W, D]`, alpha `[C, H, W, 1]`, depth `[C, H, W, 1]`, radii `[C, N, 2]`,
        means2d `[C, N, 2]`, backend); the C axis is dropped when viewmats was `[4, 4]`.
    """
    cfg = config or RenderConfig()
    cfg.check()
    single = viewmats.dim() == 2
    viewmats, Ks = (viewmats[None], Ks[None]) if single else (viewmats, Ks)
    N, C = means.shape[0], viewmats.shape[0]
    assert means.shape == (N, 3), means.shape
    if covars is None:
        assert quats is not None and quats.shape == (N, 4), None if quats is None else quats.shape
        assert scales is not None and scales.shape == (N, 3), None if scales is None else scales.shape
    else:
        assert quats is None and scales is None, "covars replaces quats and scales: pass None for both"
        assert covars.shape == (N, 3, 3), covars.shape
    assert opacities.shape == (N,), opacities.shape
    assert viewmats.shape == (C, 4, 4), viewmats.shape
    assert Ks.shape == (C, 3, 3), Ks.shape
    if sh_degree is None:
        assert colors.dim() == 2 and colors.shape[0] == N, f"colors {tuple(colors.shape)}, expected [N={N}, D]"
        D = colors.shape[1]
    else:
        assert colors.dim() == 3 and colors.shape[0] == N and colors.shape[2] == 3, colors.shape
        D = 3
    bg = torch.zeros(D, dtype=means.dtype, device=means.device) if background is None else background
    bg = bg.expand(C, D) if bg.dim() == 1 else bg
    assert bg.shape == (C, D), f"background {tuple(bg.shape)}, expected [{D}] or [{C}, {D}]"
    if width <= 0 or height <= 0:
        raise SmagaError(f"render: image size {width}x{height} must be positive")

    backend = _choose_backend(cfg, means.device)
    if backend == "gsplat":
        out = _render_gsplat(means, quats, scales, covars, opacities, colors, viewmats, Ks, width, height, bg,
                             sh_degree, cfg)  # fmt: skip
    else:
        out = _render_cpu(means, quats, scales, covars, opacities, colors, viewmats, Ks, width, height, bg,
                          sh_degree, cfg, backend)  # fmt: skip
    if single:
        out = RenderOutput(*(t[0] for t in out[:5]), backend)
    return out


def _render_cpu(means, quats, scales, covars, opacities, colors, viewmats, Ks, width, height, bg, sh_degree, cfg,
                backend) -> RenderOutput:  # fmt: skip
    """Projection in torch ops, then binning + compositing in C++ (`cpp`) or in torch (`torch`)."""
    C, N = viewmats.shape[0], means.shape[0]
    proj = _projection.project(means, quats, scales, viewmats, Ks, width, height, eps2d=cfg.eps2d,
                               near_plane=cfg.near_plane, far_plane=cfg.far_plane, mode=cfg.mode,
                               covars=covars)  # fmt: skip
    if sh_degree is None:
        rgb = colors[None].expand(C, N, colors.shape[1])
    else:
        rgb = _projection.sh_to_rgb(colors, means, viewmats, sh_degree)
    feats = torch.cat([rgb, proj.depths[..., None]], dim=-1)  # depth rides along as one more channel
    bg_full = torch.cat([bg, torch.zeros_like(bg[:, :1])], dim=-1)
    opac = opacities[None].expand(C, N)
    tile, amax = cfg.tile_size, ALPHA_MAX[cfg.mode]
    if backend == "cpp":
        from smaga.render._wrapper import bin_tiles_cpp, rasterize_cpp

        binning = bin_tiles_cpp(proj.means2d, proj.radii, proj.depths, height, width, tile)
        img, alpha, _ = rasterize_cpp(proj.means2d, proj.conics, feats, opac, bg_full, binning, height, width,
                                      tile, amax)  # fmt: skip
    else:
        offsets, pairs = _torch_impl.bin_tiles(proj.means2d, proj.radii, proj.depths, height, width, tile)
        img, trans = _torch_impl.rasterize_tiles(proj.means2d, proj.conics, feats, opac, bg_full, offsets, pairs,
                                                 height, width, tile, amax)  # fmt: skip
        alpha = 1.0 - trans
    return RenderOutput(img[..., :-1], alpha[..., None], img[..., -1:], proj.radii, proj.means2d, backend)


def _render_gsplat(means, quats, scales, covars, opacities, colors, viewmats, Ks, width, height, bg, sh_degree,
                   cfg) -> RenderOutput:  # fmt: skip
    """CUDA: gsplat.rasterization in classic mode, packed=False (checked against the C++ backend by tests/gpu
    and scripts/gpu_check.sh on a CUDA machine)."""
    from gsplat import rasterization

    renders, alphas, meta = rasterization(
        means, quats, scales, opacities, colors, viewmats, Ks, width, height,
        near_plane=cfg.near_plane, far_plane=cfg.far_plane, eps2d=cfg.eps2d, sh_degree=sh_degree,
        packed=False, tile_size=cfg.tile_size, backgrounds=bg, render_mode="RGB+D", rasterize_mode="classic",
        covars=covars,
    )  # fmt: skip
    return RenderOutput(renders[..., :-1], alphas, renders[..., -1:], meta["radii"], meta["means2d"], "gsplat")
