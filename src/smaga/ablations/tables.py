"""`smaga ablation-tables`: every row's metrics -> tables A, B, C and extrapolation, verdicts, and an HTML page.

Reads  <root>/data/ablations/<subject>/<row>/   every row of `ablations.rows` (smaga.ablations.stage)
Writes <root>/reports/ablations/
         A.csv B.csv C.csv extrapolation.csv   one line per table row: ours (metrics of `ablations.split`, or
                                                per split for extrapolation) and the paper's numbers beside them
         verdicts.json                          [{table, claim, held, detail}]
         index.html                             self-contained page (linked from reports/index.html)
       <root>/reports/ablation-metrics/<subject>/verdicts.json   {held, of, <table>: {claim: held}} (DVC metrics)

Which row goes in which table follows from its name: A<k> components, B<k> velocity window, C<k> node count,
MLP the autoregressive MLP deformer. The full model A4 also fills the paper's B4, C4 and the GNN line.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from smaga.ablations import verdicts as vd
from smaga.ablations.rows import FULL_ROW, PAPER_FULL_NODES, all_rows
from smaga.ablations.stage import metrics_dir, row_metrics, row_summary, workspace
from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.atomic import atomic_dir, atomic_file
from smaga.report import PAPER_ABLATIONS, PAPER_PSNR_BY_SPLIT

MLP_ROW = "MLP"
# (metrics JSON key, column label); LPIPS appears only where the real network ran (see docs/evaluation.md)
METRICS = [("psnr", "PSNR"), ("psnr_garment", "PSNR garment"), ("ssim", "SSIM"), ("lpips", "LPIPS"),
           ("lpips_proxy", "LPIPS proxy"),
           ("motion_error", "motion error"), ("motion_spikes", "motion spikes")]
EXTRAPOLATION_SPLITS = ("train", "test_pose", "ood")
REQUIRED = ("A0", "A1", "A2", "A3", FULL_ROW, "B0", "C0", MLP_ROW)


@dataclass
class RowResult:
    """What the tables need of one run row."""

    name: str
    about: str
    nodes: int  # node count M' of the trained graph (<= the row's target)
    paper_nodes: int | None  # the paper's M of a node-count row (PAPER_FULL_NODES for the full model)
    metrics: dict[str, dict[str, float]]  # split -> metric -> value (the row's metrics JSON)
    source: Path  # that JSON file (named in errors)


def family(names, letter: str) -> list[str]:
    """Row names `<letter><digits>` in numeric order."""
    out = [n for n in names if len(n) > 1 and n[0] == letter and n[1:].isdigit()]
    return sorted(out, key=lambda n: int(n[1:]))


def layout(cfg: SmagaConfig) -> dict[str, list[tuple[str, str]]]:
    """table -> [(label in the table, row that was run)]; the full model fills A4, B4, C4 and the GNN line."""
    rows = cfg.ablations.rows
    missing = [n for n in REQUIRED if n not in rows]
    if missing:
        raise SmagaError(f"ablations.rows: no row {', '.join(missing)} (the tables need {', '.join(REQUIRED)})")

    def with_full(letter: str) -> list[tuple[str, str]]:
        own = [(n, n) for n in family(rows, letter)]
        return own if any(n == f"{letter}4" for n, _ in own) else own + [(f"{letter}4", FULL_ROW)]

    def nodes_key(item: tuple[str, str]) -> float:
        if item[1] == FULL_ROW:
            return PAPER_FULL_NODES
        pn = rows[item[1]].paper_nodes
        return -1 if pn is None else pn  # C0 (no SMAD, profile's node count) leads the table

    return {"A": [(n, n) for n in family(rows, "A")], "B": with_full("B"),
            "C": sorted(with_full("C"), key=nodes_key), "extrapolation": [("GNN", FULL_ROW), (MLP_ROW, MLP_ROW)]}


def load_row(cfg: SmagaConfig, name: str) -> RowResult:
    path = row_metrics(cfg, name)
    if not path.is_file():
        raise SmagaError(f"{path}: no metrics for row {name} (run `dvc repro ablate@{name}`)")
    try:
        metrics = json.loads(path.read_text())
        summary = json.loads(row_summary(cfg, name).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise SmagaError(f"{workspace(cfg, name)}: unreadable row output ({err})") from None
    row = cfg.ablations.rows[name]
    paper_nodes = PAPER_FULL_NODES if name == FULL_ROW else row.paper_nodes
    return RowResult(name, row.about, int(summary["nodes"]), paper_nodes, metrics, path)


def _metric(result: RowResult, split: str, key: str) -> float:
    if split not in result.metrics:
        raise SmagaError(f"{result.source}: no split '{split}' (config key 'evaluate.splits')")
    return float(result.metrics[split].get(key, math.nan))


def build_tables(cfg: SmagaConfig, results: dict[str, RowResult]) -> dict[str, pd.DataFrame]:
    """The four tables as DataFrames (columns: row, run, about, nodes, ours..., paper_...)."""
    split = cfg.ablations.split
    keys = [k for k, _ in METRICS if any(k in r.metrics.get(split, {}) for r in results.values())]
    out = {}
    for table, items in layout(cfg).items():
        lines = []
        for label, run in items:
            r = results[run]
            line = {"row": label, "run": run, "about": r.about, "nodes": r.nodes}
            if table == "C":
                line["paper_nodes"] = r.paper_nodes if r.paper_nodes is not None else math.nan
            if table == "extrapolation":
                for s in EXTRAPOLATION_SPLITS:
                    line.update({f"{k}_{s}": _metric(r, s, k) for k in keys})
                ref = PAPER_PSNR_BY_SPLIT if label == "GNN" else {}
                line.update({f"paper_psnr_{s}": ref.get(s, math.nan) for s in EXTRAPOLATION_SPLITS})
            else:
                line.update({k: _metric(r, split, k) for k in keys})
                psnr, lpips = PAPER_ABLATIONS.get(label, (math.nan, math.nan))
                line.update({"paper_psnr": psnr, "paper_lpips": lpips})
            lines.append(line)
        out[table] = pd.DataFrame(lines)
    return out


def judge(tables: dict[str, pd.DataFrame]) -> list[dict]:
    """The verdict on each ordering the paper reports, from our PSNR."""
    def values(table: str, column: str = "psnr", rows=None) -> list[tuple[str, float]]:
        t = tables[table]
        t = t if rows is None else t[t["row"].isin(rows)]
        return list(zip(t["row"], t[column].astype(float)))

    a, b, c = values("A"), values("B"), values("C")
    sweep = [(row, v) for row, v in c if row != "C0"]
    ext = tables["extrapolation"].set_index("row")
    out = [
        ("A", vd.monotone(a, "A0 < A1 < ... < A4: every component adds PSNR")),
        ("B", vd.worst(b, "B0", "B0 (no velocity encoding) is the worst velocity window")),
        ("C", vd.sweet_spot(sweep, "node count M has a sweet spot: the best M is neither the smallest nor the "
                                   "largest")),
        ("C", vd.better(max(sweep, key=lambda r: r[1]), c[0], "SMAD at its best M beats C0 (no SMAD)")
         if sweep and c and c[0][0] == "C0" else vd.Verdict("SMAD beats C0", False, "no C0 row")),
        ("extrapolation", vd.better(("GNN", float(ext.loc["GNN", "psnr_ood"])),
                                    (MLP_ROW, float(ext.loc[MLP_ROW, "psnr_ood"])),
                                    "GNN deformer better than MLP out of distribution (OOD PSNR)")),
        ("extrapolation", vd.descending([(s, float(ext.loc["GNN", f"psnr_{s}"])) for s in EXTRAPOLATION_SPLITS],
                                        "full model: train > test > OOD PSNR")),
    ]
    return [{"table": t, **v.as_dict()} for t, v in out]


def run(cfg: SmagaConfig) -> None:
    from smaga.ablations.page import render_page

    configs = all_rows(cfg)  # validates every row before anything is read
    results = {name: load_row(cfg, name) for name in configs}
    tables = build_tables(cfg, results)
    verdicts = judge(tables)
    with atomic_dir(cfg.paths.reports() / "ablations") as tmp:
        for name, table in tables.items():
            table.to_csv(tmp / f"{name}.csv", index=False, float_format="%.6g")
        (tmp / "verdicts.json").write_text(json.dumps(verdicts, indent=1) + "\n")
        (tmp / "index.html").write_text(render_page(cfg, tables, verdicts, configs))
    with atomic_file(metrics_dir(cfg) / "verdicts.json") as tmp:
        tmp.write_text(json.dumps(verdict_metrics(verdicts), indent=1) + "\n")


def verdict_metrics(verdicts: list[dict]) -> dict:
    """The verdicts as `dvc metrics show` lists them: how many held, and each claim's outcome by table."""
    out: dict = {"held": sum(bool(v["held"]) for v in verdicts), "of": len(verdicts)}
    for v in verdicts:
        out.setdefault(v["table"], {})[v["claim"]] = bool(v["held"])
    return out

