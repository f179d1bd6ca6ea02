"""Crop around the subject and resize to the output resolution, updating the intrinsics to match.

Pixel coordinates are continuous with pixel centres at +0.5 (docs/conventions.md), so a crop at (x0, y0)
and a scale (sx, sy) map u -> (u - x0) sx exactly, and K changes the same way: fx sx, (cx - x0) sx.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smaga.extract.config import ExtractConfig
from smaga.io.subject import Camera


@dataclass
class Box:
    """A window of the native image (may reach outside it: padded black) and its output size."""

    x0: int
    y0: int
    w: int
    h: int
    out_w: int
    out_h: int

    @property
    def scale(self) -> tuple[float, float]:
        return self.out_w / self.w, self.out_h / self.h

    def is_identity(self, width: int, height: int) -> bool:
        return (self.x0, self.y0, self.w, self.h, self.out_w, self.out_h) == (0, 0, width, height, width, height)


def subject_box(bbox: tuple[int, int, int, int] | None, width: int, height: int, cfg: ExtractConfig) -> Box:
    """The crop of one camera from the union bbox (x_min, y_min, x_max, y_max; exclusive max) of its masks."""
    if not cfg.crop or bbox is None:
        x0, y0, w, h = 0, 0, width, height
    else:
        bx0, by0, bx1, by1 = bbox
        side = int(np.ceil(max(bx1 - bx0, by1 - by0) * (1 + 2 * cfg.crop_margin)))
        x0 = int(np.floor((bx0 + bx1) / 2 - side / 2))
        y0 = int(np.floor((by0 + by1) / 2 - side / 2))
        w = h = side
    if cfg.resolution <= 0:
        return Box(x0, y0, w, h, w, h)
    s = cfg.resolution / max(w, h)
    return Box(x0, y0, w, h, max(1, int(round(w * s))), max(1, int(round(h * s))))


def crop_K(K: np.ndarray, box: Box) -> np.ndarray:
    """Intrinsics [..., 3, 3] after the crop and resize of `box` (u -> (u - x0) sx, v -> (v - y0) sy)."""
    sx, sy = box.scale
    K = np.array(K, np.float64)
    K[..., 0, 0], K[..., 0, 1], K[..., 0, 2] = K[..., 0, 0] * sx, K[..., 0, 1] * sx, (K[..., 0, 2] - box.x0) * sx
    K[..., 1, 1], K[..., 1, 2] = K[..., 1, 1] * sy, (K[..., 1, 2] - box.y0) * sy
    return K


def crop_camera(cam: Camera, box: Box) -> Camera:
    """The camera of the cropped, resized images (per-frame intrinsics too, when it has them)."""
    K_frames = None if cam.K_frames is None else crop_K(cam.K_frames, box)
    return Camera(K=crop_K(cam.K, box), w2c=cam.w2c.copy(), width=box.out_w, height=box.out_h, K_frames=K_frames)


def crop_image(img: np.ndarray, box: Box) -> np.ndarray:
    """[H, W, C] or [H, W] -> the box resampled to [out_h, out_w(, C)]; anti-aliased when shrinking."""
    from scipy import ndimage

    H, W = img.shape[:2]
    if box.is_identity(W, H):
        return img
    sx, sy = box.scale
    src = img.astype(np.float32)
    sigma = [max(0.0, (1 / sy - 1) / 2), max(0.0, (1 / sx - 1) / 2)] + [0.0] * (img.ndim - 2)
    if max(sigma) > 0:  # the same pre-filter skimage.transform.resize uses
        src = ndimage.gaussian_filter(src, sigma, mode="constant")
    rows = (np.arange(box.out_h) + 0.5) / sy + box.y0 - 0.5
    cols = (np.arange(box.out_w) + 0.5) / sx + box.x0 - 0.5
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    if img.ndim == 2:
        return ndimage.map_coordinates(src, [rr, cc], order=1, mode="constant", cval=0.0)
    out = [ndimage.map_coordinates(src[..., c], [rr, cc], order=1, mode="constant", cval=0.0)
           for c in range(img.shape[2])]
    return np.stack(out, -1)
