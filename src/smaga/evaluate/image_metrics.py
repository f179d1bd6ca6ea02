"""Per-image metrics on float sRGB images in [0, 1]: PSNR, SSIM and the LPIPS proxy (docs/evaluation.md).

Every function takes `pred` and `gt` of shape [H, W, 3] and an optional boolean `mask` [H, W]; with a mask
the metric is averaged over the masked pixels only, without one over the whole image.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from smaga.evaluate.config import LpipsProxyConfig, SSIMConfig

# identical images would give an infinite PSNR; the floor keeps JSON finite (caps PSNR at 100 dB)
MSE_FLOOR = 1e-10
# Rec. 601 luma weights: the proxy compares structure, which lives mostly in luminance
LUMA = np.array([0.299, 0.587, 0.114])


def _check(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None) -> None:
    assert pred.ndim == 3 and pred.shape[-1] == 3, f"pred {pred.shape} != [H, W, 3]"
    assert gt.shape == pred.shape, f"gt {gt.shape} != pred {pred.shape}"
    assert mask is None or mask.shape == pred.shape[:2], f"mask {None if mask is None else mask.shape}"


def _masked_mean(values: np.ndarray, mask: np.ndarray | None) -> float:
    """Mean of `values` [H, W] over `mask` [H, W] (all pixels when None; 0 for an empty mask)."""
    if mask is None:
        return float(values.mean())
    return float(values[mask].mean()) if mask.any() else 0.0


def psnr(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> float:
    """10 log10(1 / MSE) with data range 1; MSE over pixels x channels (in the mask). Returns dB."""
    _check(pred, gt, mask)
    sq = ((pred.astype(np.float64) - gt.astype(np.float64)) ** 2).mean(-1)
    mse = max(_masked_mean(sq, mask), MSE_FLOOR)
    return float(10.0 * np.log10(1.0 / mse))


def _ssim_window(cfg: SSIMConfig) -> np.ndarray:
    """The 1D taps of skimage's SSIM filter: ndimage's Gaussian (truncate 3.5: 11 taps at sigma 1.5), or the
    uniform window of `win_size`."""
    if not cfg.gaussian_weights:
        return np.full(cfg.win_size, 1.0 / cfg.win_size)
    r = int(3.5 * cfg.sigma + 0.5)
    x = np.arange(-r, r + 1)
    w = np.exp(-0.5 / cfg.sigma**2 * x**2)
    return w / w.sum()


def _ssim_map(pred: np.ndarray, gt: np.ndarray, cfg: SSIMConfig) -> np.ndarray:
    """[H, W, 3] SSIM map of skimage's `structural_similarity(gt, pred, data_range=1, channel_axis=-1)`: the
    same separable filters with its 'reflect' border (numpy's 'symmetric' padding), run as one float32 torch
    convolution over the 15 maps (means, squares, product of the 3 channels), which is about 2.5 times faster
    than skimage on 256^2 frames; the map is within about 3e-6 of skimage's float64 one (tested)."""
    import torch

    w = _ssim_window(cfg)
    r = len(w) // 2
    x, y = (np.moveaxis(np.asarray(a, np.float32), -1, 0) for a in (gt, pred))
    maps = np.pad(np.concatenate([x, y, x * x, y * y, x * y]), ((0, 0), (r, r), (r, r)), mode="symmetric")
    k = torch.as_tensor(w, dtype=torch.float32)
    f = torch.nn.functional.conv2d(torch.from_numpy(maps)[None], k.view(1, 1, 1, -1).expand(15, 1, 1, -1), groups=15)
    f = torch.nn.functional.conv2d(f, k.view(1, 1, -1, 1).expand(15, 1, -1, 1), groups=15)[0].double().numpy()
    ux, uy, uxx, uyy, uxy = np.split(f, 5)
    n = cfg.win_size**2
    cov_norm = n / (n - 1) if cfg.use_sample_covariance else 1.0
    vx, vy, vxy = cov_norm * (uxx - ux * ux), cov_norm * (uyy - uy * uy), cov_norm * (uxy - ux * uy)
    c1, c2 = 0.01**2, 0.03**2  # (K1 R)^2, (K2 R)^2 with skimage's K1, K2 and data range 1
    s = ((2 * ux * uy + c1) * (2 * vxy + c2)) / ((ux * ux + uy * uy + c1) * (vx + vy + c2))
    return np.moveaxis(s, 0, -1)


def ssim(pred: np.ndarray, gt: np.ndarray, cfg: SSIMConfig, mask: np.ndarray | None = None) -> float:
    """scikit-image's SSIM (data_range 1, channel_axis -1, settings from `cfg`), computed by `_ssim_map`.

    Without a mask this is skimage's mean SSIM (which drops a border of half a window); with a mask it is the
    mean of the full SSIM map (channels averaged) over the masked pixels.
    """
    _check(pred, gt, mask)
    assert min(pred.shape[:2]) >= cfg.win_size, f"image {pred.shape[:2]} smaller than the SSIM window"
    full = _ssim_map(pred, gt, cfg)
    if mask is not None:
        return _masked_mean(full.mean(-1), mask)
    pad = (cfg.win_size - 1) // 2
    return float(full[pad : full.shape[0] - pad, pad : full.shape[1] - pad].mean())


def _gradient_magnitude(luma: np.ndarray) -> np.ndarray:
    """Prewitt gradient magnitude of [H, W] luma (GMSD's operator, normalised to unit gain per axis)."""
    gx = ndimage.prewitt(luma, axis=1, mode="nearest") / 6.0
    gy = ndimage.prewitt(luma, axis=0, mode="nearest") / 6.0
    return np.sqrt(gx**2 + gy**2)


def _downsample(img: np.ndarray) -> np.ndarray:
    """2x2 box average of [H, W] (odd trailing rows/columns dropped)."""
    h, w = img.shape[0] // 2 * 2, img.shape[1] // 2 * 2
    return img[:h, :w].reshape(h // 2, 2, w // 2, 2).mean(axis=(1, 3))


def lpips_proxy(pred: np.ndarray, gt: np.ndarray, cfg: LpipsProxyConfig, mask: np.ndarray | None = None) -> float:
    """Multi-scale gradient-magnitude dissimilarity in [0, 1]; 0 for identical images, larger is worse.

    At each of `cfg.scales` pyramid levels (2x2 box downsampling of Rec. 601 luma), the gradient-magnitude
    similarity map GMS = (2 g_p g_t + c) / (g_p^2 + g_t^2 + c) of Xue et al. (GMSD, 2014) is computed; the
    proxy is the mean over levels of mean(1 - GMS) (over the mask, downsampled with the image, when given).
    Blur lowers g_p at edges, noise raises it in flat regions and a shift moves edges off each other, so all
    three raise the proxy, as they raise LPIPS. It is not LPIPS and must never be reported under that name.
    """
    _check(pred, gt, mask)
    lp, lt = pred.astype(np.float64) @ LUMA, gt.astype(np.float64) @ LUMA
    m = None if mask is None else mask.astype(np.float64)
    levels = []
    for level in range(cfg.scales):
        if level:
            if min(lp.shape) < 4:  # a 1-2 pixel level carries no gradient; stop rather than invent one
                break
            lp, lt = _downsample(lp), _downsample(lt)
            m = None if m is None else _downsample(m)
        gp, gt_ = _gradient_magnitude(lp), _gradient_magnitude(lt)
        gms = (2 * gp * gt_ + cfg.c) / (gp**2 + gt_**2 + cfg.c)
        levels.append(_masked_mean(1.0 - gms, None if m is None else m > 0))
    return float(np.mean(levels))


def coverage(img: np.ndarray) -> np.ndarray:
    """[H, W] bool: pixels a render on black covers (any channel above zero after 8-bit quantisation)."""
    assert img.ndim == 3 and img.shape[-1] == 3, f"img {img.shape} != [H, W, 3]"
    return img.max(-1) > 0.5 / 255


def bbox(mask: np.ndarray, margin: int) -> tuple[slice, slice]:
    """Row/column slices of the bounding box of [H, W] `mask` grown by `margin` (whole image when empty)."""
    assert mask.ndim == 2, f"mask {mask.shape} != [H, W]"
    rows, cols = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
    if rows.size == 0:
        return slice(0, mask.shape[0]), slice(0, mask.shape[1])
    r0, r1 = max(rows[0] - margin, 0), min(rows[-1] + 1 + margin, mask.shape[0])
    c0, c1 = max(cols[0] - margin, 0), min(cols[-1] + 1 + margin, mask.shape[1])
    return slice(int(r0), int(r1)), slice(int(c0), int(c1))
