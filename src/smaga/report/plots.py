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


def training_plot(curves: dict[str, pd.DataFrame], title: str) -> str:
    """Each loss over the training steps on a log y axis (one training stage); returns a PNG data URI.

    Args:
        curves: loss name -> its `step` and `<loss>` columns (smaga.report.training.read_curve).
    """
    fig, ax = plt.subplots(figsize=(4.8, 2.8))
    fig.suptitle(title, fontsize=10)
    for loss, curve in curves.items():
        ax.plot(curve["step"], curve[loss], lw=1.2, label=loss)
    ax.set_yscale("log")
    ax.set_xlabel("step", fontsize=8)
    ax.set_ylabel("loss", fontsize=8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return figure_uri(fig)


def pgi_plot(bars: dict[str, float]) -> str:
    """PGI's scores at the canonical frame as horizontal bars in [0, 1] (label -> value); returns a PNG data URI."""
    fig, ax = plt.subplots(figsize=(4.8, 0.5 + 0.4 * len(bars)))
    fig.suptitle("PGI at the canonical frame", fontsize=10)
    labels = list(bars)[::-1]
    ax.barh(labels, [bars[k] for k in labels], color="C0")
    for y, k in enumerate(labels):
        ax.text(min(bars[k], 1.0) + 0.01, y, f"{bars[k]:.3f}", va="center", fontsize=8)
    ax.set_xlim(0.0, 1.15)
    ax.tick_params(labelsize=8)
    fig.tight_layout()
    return figure_uri(fig)
