"""Per-frame plots of the report: motion error and 3D error over each split's frames, one line per method."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # the report is built headless; never pick a GUI backend from the environment

import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from smaga.report.media import figure_uri  # noqa: E402


def _axes(n: int, title: str):
    fig, axes = plt.subplots(1, n, figsize=(min(3.2 * n, 12.8), 2.8), squeeze=False, sharey=True)
    fig.suptitle(title, fontsize=10)
    for ax in axes[0]:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    return fig, axes[0]


def _per_split_figure(fig, axes, splits: list[str], ylabel: str, legend_size: int) -> str:
    """Label the per-split panels (title, frame axis, y label, one legend) and encode the figure."""
    for ax, split in zip(axes, splits):
        ax.set_title(split, fontsize=9)
        ax.set_xlabel("frame of the split", fontsize=8)
    axes[0].set_ylabel(ylabel, fontsize=8)
    axes[0].legend(fontsize=legend_size)
    fig.tight_layout()
    return figure_uri(fig)


def motion_plot(frames: dict[str, pd.DataFrame], splits: list[str]) -> str:
    """Motion error per frame (first camera of each split), methods overlaid; returns a PNG data URI.

    Args:
        frames: method -> its `<method>.frames.csv` table.
    """
    fig, axes = _axes(len(splits), "motion error per frame (first camera of the split)")
    for ax, split in zip(axes, splits):
        for method, table in frames.items():
            rows = table[table["split"] == split]
            rows = rows[rows["cam"] == rows["cam"].iloc[0]] if len(rows) else rows
            ax.plot(range(len(rows)), rows["motion_error"], label=method, lw=1.2)
    return _per_split_figure(fig, axes, splits, "L1 of temporal difference", legend_size=8)


def geometry_plot(geometry: dict[str, pd.DataFrame], splits: list[str]) -> str:
    """Garment (solid) and body (dashed) error per frame in mm, methods overlaid; returns a PNG data URI."""
    fig, axes = _axes(len(splits), "3D error per frame: gt vertex to nearest Gaussian centre")
    for ax, split in zip(axes, splits):
        for k, (method, table) in enumerate(geometry.items()):
            rows = table[table["split"] == split]
            colour = f"C{k}"
            ax.plot(range(len(rows)), rows["garment_error_mm"], color=colour, lw=1.2, label=f"{method} garment")
            ax.plot(range(len(rows)), rows["body_error_mm"], color=colour, lw=1.0, ls="--", label=f"{method} body")
    return _per_split_figure(fig, axes, splits, "mm", legend_size=7)
