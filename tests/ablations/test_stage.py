"""`smaga ablate` runs a real row (graph + train-smad + evaluate) into its own workspace on the ball subject."""

from __future__ import annotations

import json

import pytest

from smaga.ablations.stage import metrics_file, resume_dir, row_metrics, workspace
from smaga.stages import run_stage
from smaga.errors import SmagaError
from tests.ablations.conftest import tiny_cfg


def test_a_row_writes_its_workspace_and_nothing_else(ball_root):
    cfg = tiny_cfg(ball_root, "ablations.row=C1")
    before = {p for p in ball_root.rglob("*")}
    run_stage("ablate", cfg)
    ws = workspace(cfg, "C1")
    metrics_out = metrics_file(cfg, "C1")  # the DVC metrics file, outside the workspace
    assert {p for p in ball_root.rglob("*") if ws not in p.parents and p != ws} - before == {
        ball_root / "data" / "ablations", ball_root / "data" / "ablations" / "ball",
        ball_root / "reports", metrics_out.parent.parent, metrics_out.parent, metrics_out}
    assert not resume_dir(cfg, "C1").exists()  # renamed into place
    assert not [p for p in ws.rglob("*") if p.is_symlink()] and not (ws / "data" / "prepared").exists()
    row = json.loads((ws / "row.json").read_text())
    graph = json.loads((ws / "reports" / "stages" / "graph" / "ball" / "summary.json").read_text())  # its counts
    # C1 = the paper's 5000 nodes scaled by tiny's 150 / 40000
    assert row["graph_nodes"] == 19 and graph["nodes"] <= 19 and row["smad"]["method"] == "ablate_C1"
    metrics = json.loads(row_metrics(cfg, "C1").read_text())
    assert set(metrics) == {"train", "test_pose", "test_view", "ood", "protocol"}
    assert metrics["test_pose"]["psnr"] > 0
    headline = json.loads(metrics_out.read_text())
    assert set(headline) == {"train", "test_pose", "test_view", "ood"}
    assert headline["test_pose"]["psnr"] == metrics["test_pose"]["psnr"]
    assert (ws / "models" / "ablate_C1" / "ball" / "model.pt").is_file()


def test_a_row_needs_a_name_and_its_inputs(ball_root):
    with pytest.raises(SmagaError, match="ablations.row: empty"):
        run_stage("ablate", tiny_cfg(ball_root))
    (ball_root / "data" / "canonical" / "ball" / "gaussians.ply").unlink()
    with pytest.raises(SmagaError, match="gaussians.ply.*distill"):
        run_stage("ablate", tiny_cfg(ball_root, "ablations.row=C0"))
    assert not (ball_root / "data" / "ablations").exists()
