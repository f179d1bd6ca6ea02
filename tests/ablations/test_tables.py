"""The tables stage on hand-written row outputs: layout, the paper's numbers beside ours, verdicts, the page.

The row outputs here are test inputs in the format `smaga ablate` writes (a metrics JSON and a summary.json
per row), chosen so that some orderings hold and some fail; test_stage.py runs real rows.
"""

from __future__ import annotations

import json
import os
import re
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from smaga.ablations.rows import all_rows
from smaga.ablations.stage import row_metrics, row_summary
from smaga.ablations.tables import verdict_metrics
from smaga.config import to_yaml
from smaga.stages import run_stage
from smaga.errors import SmagaError
from smaga.report import paper
from tests.ablations.conftest import dvc_metrics, stage_blocks, tiny_cfg
from tests.helpers import sh_ok

# test_pose PSNR per row: A monotone, B0 not the worst (B2 is), C peaks inside (at C4 = A4)
PSNR = {"A0": 20.0, "A1": 21.0, "A2": 22.0, "A3": 23.0, "A4": 24.0, "B0": 21.5, "B1": 22.5, "B2": 21.0, "B3": 23.5,
        "C0": 19.0, "C1": 20.5, "C2": 21.5, "C3": 22.5, "C5": 23.0, "MLP": 23.8}
OOD = {"A4": 22.0, "MLP": 22.5}  # the MLP beats the GNN out of distribution: that verdict must fail


def write_row(cfg, rows: dict, name: str, psnr: float, ood: float) -> None:
    """A row's output files as `smaga ablate` lays them out."""
    m = {"train": {"psnr": psnr + 2, "ssim": 0.9}, "test_pose": {"psnr": psnr, "ssim": 0.8, "lpips_proxy": 0.1},
         "ood": {"psnr": ood, "ssim": 0.7}, "protocol": {}}
    row_metrics(cfg, name).parent.mkdir(parents=True, exist_ok=True)
    row_metrics(cfg, name).write_text(json.dumps(m))
    summary = row_summary(cfg, name)
    summary.parent.mkdir(parents=True)
    summary.write_text(json.dumps({"nodes": rows[name].graph.n_nodes - 1}))


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("tables")
    cfg = tiny_cfg(tmp_path)
    rows = all_rows(cfg)
    for name, psnr in PSNR.items():
        write_row(cfg, rows, name, psnr, OOD.get(name, psnr - 1))
    run_stage("ablation-tables", cfg)
    return cfg, rows, tmp_path / "reports" / "ablations"


def test_tables_lay_out_the_paper_rows_with_its_numbers(tables):
    cfg, rows, out = tables
    assert sorted(p.name for p in out.iterdir()) == ["A.csv", "B.csv", "C.csv", "extrapolation.csv", "index.html",
                                                     "verdicts.json"]
    a, b, c = (pd.read_csv(out / f"{t}.csv") for t in "ABC")
    assert list(a["row"]) == ["A0", "A1", "A2", "A3", "A4"] and list(a["psnr"]) == [20.0, 21.0, 22.0, 23.0, 24.0]
    assert list(a["paper_psnr"]) == [paper.ABLATIONS[r][0] for r in a["row"]]
    assert list(b["row"]) == ["B0", "B1", "B2", "B3", "B4"] and b["run"].iloc[-1] == "A4"
    assert list(c["row"]) == ["C0", "C1", "C2", "C3", "C4", "C5"] and list(c["paper_nodes"].iloc[1:]) == [
        5000, 10000, 20000, 40000, 100000]
    assert c.set_index("row").loc["C4", "paper_psnr"] == paper.ABLATIONS["C4"][0]
    assert list(c["nodes"]) == [rows[r].graph.n_nodes - 1 for r in c["run"]]
    e = pd.read_csv(out / "extrapolation.csv").set_index("row")
    assert e.loc["GNN", "psnr_ood"] == 22.0 and e.loc["MLP", "psnr_ood"] == 22.5
    assert e.loc["GNN", "paper_psnr_ood"] == paper.PSNR_BY_SPLIT["ood"] and pd.isna(e.loc["MLP", "paper_psnr_ood"])


def test_verdicts_follow_the_numbers(tables):
    *_, out = tables
    held = {v["claim"].split(":")[0]: v["held"] for v in json.loads((out / "verdicts.json").read_text())}
    assert held == {
        "A0 < A1 < ... < A4": True,
        "B0 (no velocity encoding) is the worst velocity window": False,
        "node count M has a sweet spot": True,
        "SMAD at its best M beats C0 (no SMAD)": True,
        "GNN deformer better than MLP out of distribution (OOD PSNR)": False,
        "full model": True,
    }


def test_dvc_metrics_show_lists_the_verdicts(tables):
    """The tables stage's metrics block (pipelines/ablations/dvc.yaml) names the file the stage wrote, outside
    its reports/ablations output, and real DVC reads it."""
    cfg, _, out = tables
    root = out.parent.parent
    env = dict(os.environ, DVC_NO_ANALYTICS="1")
    (root / "params.yaml").write_text(to_yaml(tiny_cfg(Path("."))))
    (root / "dvc.yaml").write_text(yaml.safe_dump({"stages": {"ablation-tables": stage_blocks()["ablation-tables"]}}))
    sh_ok(["git", "init", "-q"], root, env)
    sh_ok([sys.executable, "-m", "dvc", "init", "-q"], root, env)
    data = dvc_metrics(root, env)
    assert list(data) == ["reports/ablation-metrics/ball/verdicts.json"], data
    verdicts = json.loads((out / "verdicts.json").read_text())
    assert data["reports/ablation-metrics/ball/verdicts.json"] == verdict_metrics(verdicts)
    assert data["reports/ablation-metrics/ball/verdicts.json"]["held"] == 4


def test_page_is_self_contained(tables):
    *_, out = tables
    html = (out / "index.html").read_text()
    refs = re.findall(r'(?:src|href)="([^"]*)"', html)
    assert refs and all(r.startswith("data:") for r in refs), [r[:40] for r in refs]
    assert "http" not in html and "<script" not in html and "@import" not in html
    assert html.count('src="data:image/png;base64,') == 4 and "4 of 6 orderings held" in html


def test_missing_row_output_names_the_file_and_stage(tmp_path):
    cfg = tiny_cfg(tmp_path)
    rows = all_rows(cfg)
    for name, psnr in PSNR.items():
        if name != "B2":
            write_row(cfg, rows, name, psnr, psnr)
    with pytest.raises(SmagaError, match=r"ablate_B2.json.*dvc repro ablate@B2"):
        run_stage("ablation-tables", cfg)
    assert not (tmp_path / "reports" / "ablations").exists()


def test_page_cells_show_counts_as_integers_and_metrics_with_their_precision():
    from smaga.ablations.page import _cell

    assert [_cell(v) for v in (5000.0, 0.0, 28.7921, 0.00927618, float("nan"), 989, "A4")] == [
        "5000", "0", "28.79", "0.0093", "-", "989", "A4"]
