"""The self-contained HTML page of the ablation study (templates/ablations.html.j2): no external URL."""

from __future__ import annotations

import json
import math

import jinja2
from omegaconf import OmegaConf
import pandas as pd

from smaga.ablations.rows import FULL_ROW, PAPER_FULL_NODES
from smaga.config import SmagaConfig

TITLES = {
    "A": "Table A: components (A0 base ... A4 full)",
    "B": "Table B: velocity window tau_v (B0 without velocity encoding)",
    "C": "Table C: node count M (C0 without SMAD)",
    "extrapolation": "GNN vs MLP deformer and extrapolation: train / test / OOD",
}


def _cell(value) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        if value.is_integer():  # counts that pandas turned into floats (a column with a missing value)
            return str(int(value))
        return f"{value:.4f}" if abs(value) < 1 else f"{value:.2f}"
    return str(value)


def psnr_figure(table: pd.DataFrame, name: str) -> str:
    """Our PSNR (bars, left axis) and the paper's (dots, right axis) per row; a PNG data URI.

    Two axes because the paper's numbers come from real captures at another scale; what should match is the
    shape across rows, not the level.
    """
    import matplotlib

    matplotlib.use("Agg")  # built headless; never pick a GUI backend from the environment
    import matplotlib.pyplot as plt

    from smaga.report import figure_uri

    fig, ax = plt.subplots(figsize=(6.4, 2.8))
    if name == "extrapolation":
        labels = [f"{r} {s}" for r in table["row"] for s in ("train", "test_pose", "ood")]
        ours = [table.iloc[i][f"psnr_{s}"] for i in range(len(table)) for s in ("train", "test_pose", "ood")]
        theirs = [table.iloc[i][f"paper_psnr_{s}"] for i in range(len(table)) for s in ("train", "test_pose", "ood")]
    else:
        labels, ours, theirs = list(table["row"]), list(table["psnr"]), list(table["paper_psnr"])
    x = range(len(labels))
    ax.bar(x, ours, color="C0", label="ours")
    finite = [v for v in ours if math.isfinite(v)]
    if finite:
        ax.set_ylim(min(finite) - 1.0, max(finite) + 0.5)
    ax.set_ylabel("ours: PSNR (dB)", fontsize=8)
    ax.set_xticks(list(x), labels, fontsize=7, rotation=30 if len(labels) > 6 else 0)
    ax2 = ax.twinx()
    ax2.plot(x, theirs, "o", color="C3", label="paper")
    ax2.set_ylabel("paper: PSNR (dB)", fontsize=8, color="C3")
    fig.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return figure_uri(fig)


def render_page(cfg: SmagaConfig, tables: dict[str, pd.DataFrame], verdicts: list[dict], configs: dict) -> str:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(__file__.rsplit("/", 1)[0] + "/templates"),
        autoescape=True, undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
    )
    sections = []
    for name, table in tables.items():
        sections.append({
            "name": name, "title": TITLES[name], "columns": list(table.columns),
            "rows": [[_cell(v) for v in rec] for rec in table.itertuples(index=False)],
            "figure": psnr_figure(table, name),
        })
    full = configs[FULL_ROW]
    return env.get_template("ablations.html.j2").render(
        subject=cfg.subject.name, profile=cfg.profile.name, split=cfg.ablations.split, sections=sections,
        verdicts=verdicts, held=sum(v["held"] for v in verdicts),
        scale=f"{full.graph.n_nodes} / {PAPER_FULL_NODES} = {full.graph.n_nodes / PAPER_FULL_NODES:g}",
        iterations=full.smad.train.iterations, window=full.smad.train.window_end,
        budget=json.dumps(OmegaConf.to_container(OmegaConf.structured(cfg.ablations.budget))),
    )
