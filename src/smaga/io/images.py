"""8-bit PNG (and any OpenImageIO format) read/write; arrays are float32 in [0, 1], HxWxC."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smaga.errors import SmagaError


def read_image(path: str | Path, channels: int | None = None) -> np.ndarray:
    """Read an image as float32 [H, W, C] in [0, 1] (values as stored: sRGB stays sRGB).

    Args:
        channels: 3 for RGB (drops alpha, repeats grey), 1 for a mask, None for as stored.
    """
    import OpenImageIO as oiio

    path = Path(path)
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise SmagaError(f"{path}: cannot read image ({oiio.geterror() or 'unknown format'})")
    try:
        pixels = inp.read_image(format=oiio.FLOAT)
    finally:
        inp.close()
    if pixels is None:
        raise SmagaError(f"{path}: unreadable image data")
    img = np.asarray(pixels, dtype=np.float32)
    if img.ndim == 2:
        img = img[..., None]
    if channels == 3:
        img = np.repeat(img[..., :1], 3, axis=-1) if img.shape[-1] < 3 else img[..., :3]
    elif channels == 1:
        img = img[..., :1]
    return np.ascontiguousarray(img)


def write_image(path: str | Path, img: np.ndarray) -> None:
    """Write float [H, W, C] in [0, 1] (or uint8) as an 8-bit image; format from the extension."""
    import OpenImageIO as oiio

    path = Path(path)
    arr = np.asarray(img)
    if arr.ndim == 2:
        arr = arr[..., None]
    if arr.dtype != np.uint8:
        arr = np.clip(np.rint(np.asarray(arr, np.float64) * 255.0), 0, 255).astype(np.uint8)
    h, w, c = arr.shape
    out = oiio.ImageOutput.create(str(path))
    if out is None:
        raise SmagaError(f"{path}: no image writer for this extension ({oiio.geterror()})")
    spec = oiio.ImageSpec(w, h, c, oiio.UINT8)
    if not out.open(str(path), spec):
        raise SmagaError(f"{path}: cannot open for writing ({out.geterror()})")
    ok = out.write_image(np.ascontiguousarray(arr))
    out.close()
    if not ok:
        raise SmagaError(f"{path}: write failed")
