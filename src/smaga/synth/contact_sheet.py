"""A labelled PNG grid of images (e.g. every camera of a few benchmark frames) for a quick visual check."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from smaga.errors import SmagaError
from smaga.io.atomic import atomic_file

_LABEL_PX = 18  # height of the label strip above each tile, in output pixels
_GAP_PX = 4


def _as_rgb(img: np.ndarray, label: str) -> np.ndarray:
    """[H, W], [H, W, 1] or [H, W, 3|4] float in [0, 1] or uint8 -> [H, W, 3] float in [0, 1]."""
    a = np.asarray(img)
    if a.ndim == 2:
        a = a[..., None]
    if a.ndim != 3 or a.shape[-1] not in (1, 3, 4) or a.shape[0] == 0 or a.shape[1] == 0:
        raise SmagaError(f"contact sheet tile {label!r}: image {np.shape(img)} is not [H, W], [H, W, 1|3|4]")
    a = a.astype(np.float64) / 255.0 if a.dtype == np.uint8 else a.astype(np.float64)
    if not np.isfinite(a).all():
        raise SmagaError(f"contact sheet tile {label!r}: image contains NaN or inf")
    a = np.repeat(a, 3, axis=-1) if a.shape[-1] == 1 else a[..., :3]
    return np.clip(a, 0.0, 1.0)


def write_contact_sheet(path: str | Path, tiles: Sequence[tuple[str, np.ndarray]], columns: int,
                        scale: int = 2) -> None:
    """Write tiles as one labelled grid PNG, atomically.

    Args:
        path: output file (.png).
        tiles: (label, image) pairs in reading order; images [H, W] or [H, W, 1|3|4], float in [0, 1] or
            uint8, any sizes (each cell is as large as the largest tile; smaller tiles sit top-left).
        columns: tiles per row.
        scale: integer pixel magnification of every tile (nearest neighbour, so pixels stay visible).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not tiles:
        raise SmagaError(f"{path}: contact sheet has no tiles")
    if int(columns) != columns or columns < 1 or int(scale) != scale or scale < 1:
        raise SmagaError(f"{path}: contact sheet columns {columns} and scale {scale} must be positive integers")
    images = [np.kron(_as_rgb(img, label), np.ones((scale, scale, 1))) for label, img in tiles]
    cell_h = max(i.shape[0] for i in images)
    cell_w = max(i.shape[1] for i in images)
    columns = min(int(columns), len(images))
    rows = -(-len(images) // columns)
    step_w, step_h = cell_w + _GAP_PX, cell_h + _LABEL_PX + _GAP_PX
    width_px, height_px = columns * step_w + _GAP_PX, rows * step_h + _GAP_PX
    canvas = np.zeros((height_px, width_px, 3))
    for k, img in enumerate(images):
        r, c = divmod(k, columns)
        y, x = r * step_h + _GAP_PX + _LABEL_PX, c * step_w + _GAP_PX
        canvas[y:y + img.shape[0], x:x + img.shape[1]] = img
    dpi = 100
    # One figure pixel per canvas pixel: the image fills the whole figure, and labels are drawn on top of
    # the label strips in pixel coordinates (the Figure API avoids pyplot's global state).
    fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(canvas, interpolation="nearest", extent=(0, width_px, height_px, 0))
    ax.set_xlim(0, width_px)
    ax.set_ylim(height_px, 0)
    ax.axis("off")
    for k, (label, _) in enumerate(tiles):
        r, c = divmod(k, columns)
        ax.text(c * step_w + _GAP_PX + 2, r * step_h + _GAP_PX + _LABEL_PX / 2, str(label), color="white",
                fontsize=8, va="center", ha="left", clip_on=True)
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png", facecolor="black")
