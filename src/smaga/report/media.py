"""Images for the report, inlined as `data:` URIs so the page needs no other file and no network."""

from __future__ import annotations

import base64
import io

import numpy as np
from matplotlib import colormaps

SEPARATOR = 2  # white pixels between the panels of a comparison strip


def to_uint8(img: np.ndarray) -> np.ndarray:
    """[H, W, 3] float in [0, 1] -> uint8."""
    assert img.ndim == 3 and img.shape[-1] == 3, f"img {img.shape} != [H, W, 3]"
    return np.clip(np.rint(img * 255.0), 0, 255).astype(np.uint8)


def enlarge(img: np.ndarray, height: int) -> np.ndarray:
    """Nearest-neighbour integer upscale of [H, W, C] to about `height` rows (tiny renders stay crisp)."""
    factor = max(1, height // img.shape[0])
    return np.repeat(np.repeat(img, factor, axis=0), factor, axis=1)


def error_image(pred: np.ndarray, gt: np.ndarray, gain: float) -> np.ndarray:
    """[H, W, 3] float: the magma colour map of gain * mean |pred - gt| over channels, clipped to [0, 1]."""
    assert pred.shape == gt.shape and pred.ndim == 3, f"pred {pred.shape} vs gt {gt.shape}"
    err = np.clip(gain * np.abs(pred.astype(np.float64) - gt).mean(-1), 0.0, 1.0)
    return colormaps["magma"](err)[..., :3].astype(np.float32)


def strip(panels: list[np.ndarray]) -> np.ndarray:
    """[H, W, 3] uint8 panels side by side with white separators: [H, sum W + separators, 3]."""
    h = panels[0].shape[0]
    assert all(p.shape[0] == h and p.dtype == np.uint8 for p in panels), [p.shape for p in panels]
    gap = np.full((h, SEPARATOR, 3), 255, np.uint8)
    parts = [x for p in panels for x in (p, gap)][:-1]
    return np.concatenate(parts, axis=1)


def png_uri(img: np.ndarray) -> str:
    """A `data:image/png;base64,...` URI of a uint8 [H, W, 3] image."""
    from PIL import Image

    assert img.dtype == np.uint8 and img.ndim == 3, f"img {img.dtype} {img.shape}"
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def gif_uri(frames: list[np.ndarray], fps: float) -> str:
    """A looping animated GIF `data:` URI of uint8 [H, W, 3] frames (all the same shape)."""
    from PIL import Image

    assert frames and all(f.shape == frames[0].shape and f.dtype == np.uint8 for f in frames), "bad frames"
    images = [Image.fromarray(f) for f in frames]
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=int(round(1000 / fps)),
                   loop=0, optimize=False)
    return "data:image/gif;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def figure_uri(fig) -> str:
    """A `data:` URI of a matplotlib figure as PNG (no Software metadata, so the bytes are reproducible)."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def mp4_uri(frames, fps: float, crf: int) -> str:
    """A `data:video/mp4;base64,...` URI of H.264 frames (an iterable of [H, W, 3] uint8 or float in [0, 1]),
    encoded one frame at a time (smaga.io.video)."""
    import tempfile
    from pathlib import Path

    from smaga.io.video import VideoWriter

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "video.mp4"
        with VideoWriter(path, fps, crf) as video:
            for frame in frames:
                video.write(frame)
        return "data:video/mp4;base64," + base64.b64encode(path.read_bytes()).decode("ascii")
