"""`smaga experiment distill`: distill's rules swept over one gathering of their inputs, scored as the stage scores
them; its flags and errors."""

import json
import shutil

import pytest

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.experiments import pgi
from smaga.experiments.frontier import GRID, Config, frontier, main, parse_args, parse_grid, run
from smaga.stages import run_stage
from tests.helpers.spinning_ball import make_spinning_ball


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
                      ("threshold=a", "not numbers"), ("threshold=", "no values"),
                      ("shell=0.03", "RULE one of threshold, carve_fraction")):  # shell: retired after 0429a94
        with pytest.raises(SmagaError, match=msg):
            parse_grid([spec])


def test_flags_parse_into_the_config():
    assert parse_args([]) == Config()
    exp = parse_args(["--grid", "threshold=5", "--grid", "carve_fraction=1", "--threads", "1", "--json", "a=b"])
    assert exp == Config(grid=["threshold=5", "carve_fraction=1"], threads=1, json=True, overrides=["a=b"])


@pytest.fixture(scope="module")
def trained_ball(tmp_path_factory):
    root = tmp_path_factory.mktemp("experiment_distill")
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


def test_experiment_pgi_frontier_sweeps_the_rows_model(trained_ball):
    cfg = compose(trained_ball)
    res = pgi.run(cfg, pgi.Config(rows=["learned"], iterations=10, frontier=True,
                                  grid=["carve_fraction=0.5,1", "hidden_fraction=0.9", "silhouette_fraction=0.95"]))
    row = res["learned"]
    # the sweep's default is the row's own distillation of the same model
    assert row["frontier"]["default"]["coverage"] == row["coverage_gaussians"]
    assert row["frontier"]["default"]["precision"] == row["precision_gaussians"]
    assert [r["carve_fraction"] for r in row["frontier"]["rows"]] == [0.5, 1.0]


def test_experiment_distill_errors_are_one_line(trained_ball, tmp_path, ball_subject, capsys, monkeypatch):
    with pytest.raises(SmagaError, match="--grid 'carve=1'"):
        main(["--grid", "carve=1", *trained_ball])
    with pytest.raises(SmagaError, match="--grid needs --frontier"):
        pgi.main(["--grid", "carve_fraction=1", *trained_ball])
    with pytest.raises(SmagaError, match="distill.carve_fraction: 1.5"):
        main(["--grid", "carve_fraction=1.5", *trained_ball])
    with monkeypatch.context() as m:  # a share out of its domain fails before a row is set up and trained
        m.setattr(pgi, "setup", lambda *a: pytest.fail("experiment pgi set up a row before checking --grid"))
        with pytest.raises(SmagaError, match="distill.hidden_fraction: 2.0"):
            pgi.run(compose(trained_ball), pgi.Config(rows=["truth"], iterations=10, frontier=True,
                                                      grid=["hidden_fraction=2"]))
    shutil.copytree(ball_subject, tmp_path / "data" / "prepared" / "ball")
    shutil.rmtree(tmp_path / "data" / "prepared" / "ball" / "gt")
    nerf = compose(trained_ball).paths.models("nerf4d", "ball")
    shutil.copytree(nerf, tmp_path / "models" / "nerf4d" / "ball")
    with pytest.raises(SmagaError, match="gt: experiment distill needs a synthetic subject's ground truth"):
        main([f"paths.root={tmp_path}", "subject.name=ball", "profile=tiny"])
    main(["--threads", "1", "--grid", "carve_fraction=0.5,1", *trained_ball])
    out = capsys.readouterr().out
    assert "frontier of 32 settings" in out and "distill's defaults: coverage" in out
