"""Pure-PyTorch tile binning and alpha compositing: the plainly written oracle of the C++ backend.

Slow (a Python loop over tiles, autograd for the backward) but short enough to check by eye, and it runs
on any torch device. Every expression that decides a skip or an early stop is written exactly like
csrc/common.h and csrc/forward.cpp (the exp in double; the transmittance as torch.cumprod, which
accumulates in double on CPU exactly like the C++ loop), so the two backends take the same decisions.
"""

from __future__ import annotations

import torch
from torch import Tensor

ALPHA_MIN = 1.0 / 255.0  # pairs below are skipped
TRANS_MIN = 1e-4  # a Gaussian that would bring T to or below this stops the pixel and is not composited


@torch.no_grad()
def bin_tiles(
    means2d: Tensor,  # [I, N, 2]
    radii: Tensor,  # [I, N, 2] int
    depths: Tensor,  # [I, N]
    height: int,
    width: int,
    tile: int,
) -> tuple[Tensor, Tensor]:
    """Front-to-back tile lists.

    Returns:
        tile_offsets `[I*T + 1]` int64 (T = tiles per image, row-major) and pair_gauss `[M]` int64: the flat
        Gaussian ids (i*N + g) of tile t are pair_gauss[tile_offsets[t]:tile_offsets[t+1]], nearest first
        (ties by index).
    """
    I, N = means2d.shape[:2]
    assert means2d.shape == (I, N, 2), means2d.shape
    assert radii.shape == (I, N, 2), radii.shape
    assert depths.shape == (I, N), depths.shape
    tx, ty = (width + tile - 1) // tile, (height + tile - 1) // tile
    dev = means2d.device
    tm = means2d / tile
    tr = radii.to(means2d.dtype) / tile
    lo = torch.floor(tm - tr).long()
    hi = torch.ceil(tm + tr).long()
    lim = torch.tensor([tx, ty], device=dev)
    lo = torch.minimum(lo.clamp(min=0), lim)
    hi = torch.minimum(hi.clamp(min=0), lim)
    size = (hi - lo).clamp(min=0)  # [I, N, 2]
    count = (size[..., 0] * size[..., 1] * (radii > 0).all(-1)).reshape(-1)  # [I*N]
    gid = torch.repeat_interleave(torch.arange(I * N, device=dev), count)  # [M]
    first = torch.cumsum(count, 0) - count
    j = torch.arange(gid.numel(), device=dev) - first[gid]  # index of the pair inside its rectangle
    lo, size = lo.reshape(-1, 2)[gid], size.reshape(-1, 2)[gid]
    x = lo[:, 0] + j % size[:, 0].clamp(min=1)
    y = lo[:, 1] + j // size[:, 0].clamp(min=1)
    tile_id = (gid // N) * (tx * ty) + y * tx + x
    rank = torch.empty((I, N), dtype=torch.long, device=dev)
    rank.scatter_(1, torch.sort(depths, dim=1, stable=True).indices, torch.arange(N, device=dev).expand(I, N))
    order = torch.sort(tile_id * N + rank.reshape(-1)[gid]).indices
    counts = torch.bincount(tile_id, minlength=I * tx * ty)
    tile_offsets = torch.cat([torch.zeros(1, dtype=torch.long, device=dev), torch.cumsum(counts, 0)])
    return tile_offsets, gid[order]


def rasterize_tiles(
    means2d: Tensor,  # [I, N, 2]
    conics: Tensor,  # [I, N, 3]
    colors: Tensor,  # [I, N, D]
    opacities: Tensor,  # [I, N]
    background: Tensor,  # [I, D]
    tile_offsets: Tensor,  # [I*T + 1]
    pair_gauss: Tensor,  # [M]
    height: int,
    width: int,
    tile: int,
    alpha_max: float = 0.999,
    pixel_offset: float = 0.5,
) -> tuple[Tensor, Tensor]:
    """Composite the binned Gaussians front to back; differentiable through autograd.

    Returns: image `[I, H, W, D]` (= sum_i w_i c_i + T_final * background) and T_final `[I, H, W]`.
    """
    I, N, D = colors.shape
    assert means2d.shape == (I, N, 2), means2d.shape
    assert conics.shape == (I, N, 3), conics.shape
    assert opacities.shape == (I, N), opacities.shape
    assert background.shape == (I, D), background.shape
    tx, ty = (width + tile - 1) // tile, (height + tile - 1) // tile
    assert tile_offsets.shape == (I * tx * ty + 1,), tile_offsets.shape
    dev, dt = means2d.device, means2d.dtype
    m, q, c, o = means2d.reshape(-1, 2), conics.reshape(-1, 3), colors.reshape(-1, D), opacities.reshape(-1)
    offsets = tile_offsets.tolist()
    local = torch.arange(tile * tile, device=dev)
    pix_ids, values, trans = [], [], []
    for t in range(I * tx * ty):
        begin, end = offsets[t], offsets[t + 1]
        if begin == end:
            continue
        img, rest = divmod(t, tx * ty)
        xs = (rest % tx) * tile + local % tile
        ys = (rest // tx) * tile + local // tile
        keep_px = (xs < width) & (ys < height)
        xs, ys = xs[keep_px], ys[keep_px]
        ids = pair_gauss[begin:end]
        dx = m[ids, 0][None, :] - (xs.to(dt) + pixel_offset)[:, None]  # [P, K]
        dy = m[ids, 1][None, :] - (ys.to(dt) + pixel_offset)[:, None]
        a, b, cc = q[ids, 0][None, :], q[ids, 1][None, :], q[ids, 2][None, :]
        sigma = 0.5 * (a * dx * dx + cc * dy * dy) + b * dx * dy
        vis = torch.exp(-sigma.double()).to(dt)
        alpha = torch.clamp_max(o[ids][None, :] * vis, alpha_max)
        alpha = torch.where((sigma >= 0) & (alpha >= ALPHA_MIN), alpha, torch.zeros_like(alpha))
        t_incl = torch.cumprod(1 - alpha, dim=1)  # T after each Gaussian
        composited = t_incl > TRANS_MIN  # a prefix of each row: T never grows
        t_prev = torch.cat([torch.ones_like(t_incl[:, :1]), t_incl[:, :-1]], dim=1)
        weights = torch.where(composited, alpha * t_prev, torch.zeros_like(alpha))
        t_final = torch.cumprod(1 - torch.where(composited, alpha, torch.zeros_like(alpha)), dim=1)[:, -1]
        pix_ids.append((img * height + ys) * width + xs)
        values.append(weights @ c[ids] + t_final[:, None] * background[img])
        trans.append(t_final)
    base = background.repeat_interleave(height * width, dim=0)  # [I*H*W, D]: empty tiles show background
    image, t_all = base, torch.ones(I * height * width, dtype=dt, device=dev)
    if pix_ids:
        idx = torch.cat(pix_ids)
        image = image.index_copy(0, idx, torch.cat(values))
        t_all = t_all.index_copy(0, idx, torch.cat(trans))
    return image.reshape(I, height, width, D), t_all.reshape(I, height, width)
