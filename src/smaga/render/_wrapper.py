"""autograd glue of the C++ CPU rasterizer: contiguous inputs in, hand-written backward out."""

from __future__ import annotations

import torch
from torch import Tensor

from smaga.render._backend import load_cpp


class Binning(tuple):
    """(tile_offsets [I*T+1], pair_gauss [M], gauss_offsets [I*N+1], gauss_pairs [M]), all int32."""


def bin_tiles_cpp(
    means2d: Tensor,  # [I, N, 2]
    radii: Tensor,  # [I, N, 2]
    depths: Tensor,  # [I, N]
    height: int,
    width: int,
    tile: int,
) -> Binning:
    """Front-to-back tile lists (same order as `_torch_impl.bin_tiles`) plus each Gaussian's pair list."""
    I, N = means2d.shape[:2]
    assert means2d.shape == (I, N, 2) and radii.shape == (I, N, 2) and depths.shape == (I, N), (
        means2d.shape, radii.shape, depths.shape)  # fmt: skip
    with torch.no_grad():
        out = load_cpp().bin_tiles(
            means2d.detach().contiguous(), radii.int().contiguous(), depths.detach().contiguous(),
            height, width, tile,
        )  # fmt: skip
    return Binning(out)


class _RasterizeCpp(torch.autograd.Function):
    @staticmethod
    def forward(ctx, means2d, conics, colors, opacities, background, binning, height, width, tile, alpha_max):
        I, N, D = colors.shape
        tile_offsets, pair_gauss, gauss_offsets, gauss_pairs = binning
        flat = (means2d.reshape(I * N, 2).contiguous(), conics.reshape(I * N, 3).contiguous(),
                colors.reshape(I * N, D).contiguous(), opacities.reshape(I * N).contiguous())  # fmt: skip
        bg = background.contiguous()
        image, trans, n_contrib = load_cpp().rasterize_forward(
            *flat, bg, tile_offsets, pair_gauss, height, width, tile, alpha_max, 0.5
        )
        ctx.save_for_backward(*flat, bg, trans, n_contrib, tile_offsets, pair_gauss, gauss_offsets, gauss_pairs)
        ctx.meta = (I, N, D, height, width, tile, alpha_max)
        ctx.mark_non_differentiable(trans)
        return image, 1.0 - trans, trans

    @staticmethod
    def backward(ctx, v_image, v_alpha, _v_trans):
        I, N, D, height, width, tile, alpha_max = ctx.meta
        m, q, c, o, bg, trans, n_contrib, toff, pg, goff, gp = ctx.saved_tensors
        v_image = torch.zeros_like(trans)[..., None].expand(I, height, width, D) if v_image is None else v_image
        v_alpha = torch.zeros_like(trans) if v_alpha is None else v_alpha
        v_image, v_alpha = v_image.contiguous(), v_alpha.contiguous()
        v_m, v_q, v_c, v_o = load_cpp().rasterize_backward(
            m, q, c, o, bg, toff, pg, goff, gp, trans, n_contrib, v_image, v_alpha,
            height, width, tile, alpha_max, 0.5,
        )  # fmt: skip
        v_bg = (v_image * trans[..., None]).sum(dim=(1, 2)) if ctx.needs_input_grad[4] else None
        return (v_m.reshape(I, N, 2), v_q.reshape(I, N, 3), v_c.reshape(I, N, D), v_o.reshape(I, N), v_bg,
                None, None, None, None, None)  # fmt: skip


def rasterize_cpp(
    means2d: Tensor,  # [I, N, 2]
    conics: Tensor,  # [I, N, 3]
    colors: Tensor,  # [I, N, D]
    opacities: Tensor,  # [I, N]
    background: Tensor,  # [I, D]
    binning: Binning,
    height: int,
    width: int,
    tile: int,
    alpha_max: float = 0.999,
) -> tuple[Tensor, Tensor, Tensor]:
    """C++ compositing. Returns image `[I, H, W, D]`, alpha `[I, H, W]` and T_final `[I, H, W]` (no grad)."""
    I, N, D = colors.shape
    assert means2d.shape == (I, N, 2), means2d.shape
    assert conics.shape == (I, N, 3), conics.shape
    assert opacities.shape == (I, N), opacities.shape
    assert background.shape == (I, D), background.shape
    return _RasterizeCpp.apply(means2d, conics, colors, opacities, background, binning, height, width, tile,
                               alpha_max)  # fmt: skip
