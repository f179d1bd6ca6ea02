"""`smaga graph` from a .ply on disk to the graph file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from smaga.stages import run_stage
from smaga.config import compose
from smaga.errors import SmagaError
from smaga.graph.io import graph_path, load_graph
from smaga.io.ply import GaussianPly, write_ply
from tests.helpers.smad_scene import skirt_gaussians


def test_graph_stage_reads_ply_and_writes_graph(tmp_path):
    cfg = compose([f"paths.root={tmp_path}", "subject.name=skirt", "graph.n_nodes=60", "graph.k=5"])
    with pytest.raises(SmagaError, match="gaussians.ply"):
        run_stage("graph", cfg)
    g = skirt_gaussians(300)
    write_ply(cfg.paths.canonical("skirt") / "gaussians.ply", GaussianPly(
        means=g.means.astype(np.float32), sh_dc=g.colours_dc, sh_rest=np.zeros((300, 0, 3), np.float32),
        opacity_logits=g.opacity_logit, log_scales=g.log_scales, quats=g.quats))
    run_stage("graph", cfg)
    graph = load_graph(graph_path(cfg.paths, "skirt"))
    assert 50 <= len(graph.nodes) <= 60 and graph.assignment.shape == (300,)
    summary = json.loads((cfg.paths.stage_report("graph", "skirt") / "summary.json").read_text())
    assert summary["nodes"] == len(graph.nodes) and summary["k"] == 5
