"""`smaga bench distill`: distill's rules swept over one gathering of their inputs, scored as the stage scores them."""

import json
import shutil

import pytest

from smaga.bench.cli import main as bench_main
from smaga.bench.frontier import GRID, frontier, parse_grid, run
from smaga.bench.pgi import run as run_pgi
from smaga.cli import run_stage
from smaga.config import compose
from smaga.errors import SmagaError
from tests.nerf4d.ball import make_spinning_ball


def test_frontier_keeps_the_rows_no_other_row_beats_on_both_figures():
    rows = [{"coverage": c, "precision": p} for c, p in
            [(0.9, 0.8), (0.8, 0.9), (0.85, 0.85), (0.8, 0.8), (0.9, 0.7), (0.9, 0.8), (0.7, 0.95)]]
    # (0.8, 0.8) is beaten by (0.85, 0.85); (0.9, 0.7) by (0.9, 0.8); a tie beats neither copy
    assert frontier(rows) == [True, True, True, False, False, True, True]


def test_parse_grid_replaces_a_rules_values_and_names_what_is_wrong():
    assert parse_grid([]) == GRID
    grid = parse_grid(["carve_fraction=0.6", "threshold=5,10"])
    assert grid["carve_fraction"] == [0.6] and grid["threshold"] == [5.0, 10.0]
    assert grid["hidden_fraction"] == GRID["hidden_fraction"]
    for spec, msg in (("carve=0.5", "RULE one of threshold"), ("threshold", "expected RULE=V1,V2"),
                      ("shell=a", "not numbers"), ("shell=", "no values")):
        with pytest.raises(SmagaError, match=msg):
            parse_grid([spec])


@pytest.fixture(scope="module")
def trained_ball(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench_distill")
    make_spinning_ball(root)
    overrides = [f"paths.root={root}", "subject.name=ball", "profile=tiny"]
    run_stage("nerf4d", compose(overrides))
    return overrides


def _stage(overrides: list[str]) -> dict:
    cfg = compose(overrides)
    run_stage("distill", cfg)
    return json.loads((cfg.paths.canonical("ball") / "pgi_metrics.json").read_text())


def test_every_swept_setting_scores_what_the_stage_gives_at_it(trained_ball):
    cfg = compose(trained_ball)
    t = cfg.distill.threshold
    grid = {"threshold": [t, 4 * t], "carve_fraction": [0.3, 1.0], "silhouette_fraction": [0.0, 1.0]}
    res = run(cfg, grid)
    assert len(res["rows"]) == 8
    default = _stage(trained_ball)
    assert res["default"]["coverage"] == default["coverage_gaussians"]
    assert res["default"]["precision"] == default["precision_gaussians"]
    for row in res["rows"]:
        settings = [f"distill.{k}={row[k]}" for k in grid]
        stage = _stage(trained_ball + settings)  # the stage at that setting, gathered afresh
        assert (row["coverage"], row["precision"], row["n_gaussians"]) == (
            stage["coverage_gaussians"], stage["precision_gaussians"], stage["n_gaussians"]), settings
        assert row["meets_bar"] == (row["coverage"] >= 0.95 and row["precision"] >= 0.90)
    # the rules matter on the ball, so the comparison above could fail
    assert len({(r["coverage"], r["precision"], r["n_gaussians"]) for r in res["rows"]}) >= 3
    assert any(r["frontier"] for r in res["rows"])


def test_bench_pgi_frontier_sweeps_the_rows_model(trained_ball):
    cfg = compose(trained_ball)
    res = run_pgi(cfg, ["learned"], iterations=10, grid={"carve_fraction": [0.5, 1.0]})
    row = res["learned"]
    # the sweep's default is the row's own distillation of the same model
    assert row["frontier"]["default"]["coverage"] == row["coverage_gaussians"]
    assert row["frontier"]["default"]["precision"] == row["precision_gaussians"]
    assert [r["carve_fraction"] for r in row["frontier"]["rows"]] == [0.5, 1.0]


def test_bench_distill_errors_are_one_line(trained_ball, tmp_path, ball_subject, capsys, monkeypatch):
    with pytest.raises(SmagaError, match="--grid 'carve=1'"):
        bench_main(["distill", "--grid", "carve=1", *trained_ball])
    with pytest.raises(SmagaError, match="--grid needs --frontier"):
        bench_main(["pgi", "--grid", "carve_fraction=1", *trained_ball])
    with pytest.raises(SmagaError, match="distill.carve_fraction: 1.5"):
        bench_main(["distill", "--grid", "carve_fraction=1.5", *trained_ball])
    with monkeypatch.context() as m:  # a share out of its domain fails before a row is set up and trained
        m.setattr("smaga.bench.pgi.setup", lambda *a: pytest.fail("bench pgi set up a row before checking --grid"))
        with pytest.raises(SmagaError, match="distill.hidden_fraction: 2.0"):
            run_pgi(compose(trained_ball), ["truth"], iterations=10, grid={"hidden_fraction": [2.0]})
    shutil.copytree(ball_subject, tmp_path / "data" / "prepared" / "ball")
    shutil.rmtree(tmp_path / "data" / "prepared" / "ball" / "gt")
    nerf = compose(trained_ball).paths.models("nerf4d", "ball")
    shutil.copytree(nerf, tmp_path / "models" / "nerf4d" / "ball")
    with pytest.raises(SmagaError, match="gt: bench distill needs a synthetic subject's ground truth"):
        bench_main(["distill", f"paths.root={tmp_path}", "subject.name=ball", "profile=tiny"])
    bench_main(["distill", "--threads", "1", "--grid", "carve_fraction=0.5,1", *trained_ball])
    out = capsys.readouterr().out
    assert "frontier of 32 settings" in out and "distill's defaults: coverage" in out
