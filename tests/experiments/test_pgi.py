"""`smaga experiment pgi`: the 4D NeRF trained through the ground truth's deformation, beside the pipeline's own
path; its flags and errors."""

import json
import shutil

import numpy as np
import pytest
import torch

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.experiments.pgi import Config, fit_truth, main, parse_args, run
from smaga.nerf4d import FieldSpec, NeRF4D
from smaga.stages import run_stage
from tests.helpers.warp_scene import T, still_skeleton, swinging_vertices, views
from tests.helpers.spinning_ball import distill_and_experiment_warp, make_spinning_ball


def test_fit_truth_carries_the_swing_and_freezes_the_residual():
    model = NeRF4D(FieldSpec([8], 2, 8, T, 8), np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.0]), n_times=T)
    verts, swing = swinging_vertices()
    err = fit_truth(model, still_skeleton(), views(), [verts], w_tv=1.0, w_time=1.0, iterations=300, lr=0.02)
    # the identity skeleton leaves the whole swing to the residual: it must now put each vertex back on its
    # canonical-frame position, to a small part of the 5.4 cm median swing
    x = torch.as_tensor(verts[1:]).reshape(-1, 3)
    times = torch.arange(1, T).repeat_interleave(verts.shape[1])
    with torch.no_grad():
        back = x + model.offset(x, times)
    want = torch.as_tensor(verts[0]).repeat(T - 1, 1)
    residual = (back - want).norm(dim=-1)
    median_swing = float(np.median(np.linalg.norm(swing[1:], axis=1)))
    assert float(residual.median()) < 0.1 * median_swing
    assert err["median_cm"] == pytest.approx(100 * float(residual.median()), rel=1e-4)
    # frozen: a training step through the offsets moves everything but the residual
    assert not any(p.requires_grad for p in model.deform.parameters())
    before = {k: v.clone() for k, v in model.state_dict().items()}
    opt = torch.optim.Adam(model.parameters(), lr=0.1)
    sigma, _ = model.canonical(back, times)
    sigma.mean().backward()
    opt.step()
    changed = {k for k, v in model.state_dict().items() if not torch.equal(v, before[k])}
    assert changed and not any(k.startswith("deform.") for k in changed)


def test_flags_parse_into_the_config():
    assert parse_args([]) == Config()
    exp = parse_args(["--rows", "truth", "--iterations", "9", "--frontier", "--grid", "threshold=5,10", "--threads",
                      "1", "--json", "subject=dress"])
    assert exp == Config(rows=["truth"], iterations=9, frontier=True, grid=["threshold=5,10"], threads=1, json=True,
                         overrides=["subject=dress"])


@pytest.fixture(scope="module")
def ball_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("experiment_pgi")
    make_spinning_ball(root)
    return root


def test_learned_row_is_the_pipeline_and_truth_row_keeps_its_residual(ball_root, capsys):
    overrides = [f"paths.root={ball_root}", "subject.name=ball", "profile=tiny"]
    cfg = compose(overrides)
    run_stage("nerf4d", cfg)
    warped = distill_and_experiment_warp(ball_root, ball_root / "data" / "prepared" / "ball", cfg, capsys,
                                         iterations=100, stride=6)
    # the ground-truth ball translates while its poses say it spins: the skeleton leaves the spin (a turn of the
    # ball, tens of cm), and even the tiny profile's coarse residual fitted to it removes a good part
    for part in warped.values():
        assert part["skeleton"]["median_cm"] > 10 and part["fitted"]["median_cm"] < 0.8 * part["skeleton"]["median_cm"]
    stage = json.loads((ball_root / "data" / "canonical" / "ball" / "pgi_metrics.json").read_text())
    main(["--rows", "learned,truth", "--threads", "1", "--iterations", "50", "--json", *overrides])
    res = json.loads(capsys.readouterr().out)
    assert set(res) == {"learned", "truth"}
    for key in ("coverage_gaussians", "precision_gaussians", "n_gaussians"):
        # the same seed, hull, schedule and distillation as `smaga nerf4d` + `smaga distill`
        assert res["learned"][key] == stage[key], key
    assert res["learned"]["silhouette_iou"] == pytest.approx(stage["silhouette_iou"], abs=1e-12)
    for part in ("garment", "body"):  # the learned row's warp error is `experiment warp`'s on the stage's checkpoint
        for q in ("median_cm", "p90_cm"):
            assert res["learned"][f"warp_{part}_{q}"] == pytest.approx(warped[part]["residual"][q], rel=1e-5)
    assert res["learned"]["residual_moved_cm"] > 0  # the pipeline's residual trains
    assert res["truth"]["residual_moved_cm"] == 0.0  # the truth's is frozen
    assert "truth_fit_median_cm" in res["truth"] and "truth_fit_median_cm" not in res["learned"]
    for row in res.values():
        assert 0 <= row["coverage_gaussians"] <= 1 and 0 <= row["precision_gaussians"] <= 1
        terms = {k: v for k, v in row.items() if k.startswith("objective_") and k != "objective_total"}
        assert terms["objective_rgb"] > 0 and terms["objective_alpha"] > 0
        assert row["objective_total"] == pytest.approx(sum(terms.values()), rel=1e-6)  # float32 sums


def test_experiment_pgi_checks_its_arguments_and_needs_ground_truth(tmp_path, ball_root, ball_subject):
    cfg = compose([f"paths.root={ball_root}", "subject.name=ball", "profile=tiny"])
    with pytest.raises(SmagaError, match="--rows learned,started: expected some of learned,truth"):
        run(cfg, Config(rows=["learned", "started"], iterations=10))
    with pytest.raises(SmagaError, match="--iterations must be positive"):
        run(cfg, Config(rows=["truth"], iterations=0))
    with pytest.raises(SmagaError, match="experiment pgi: --grid needs --frontier"):
        main(["--grid", "carve_fraction=1", f"paths.root={ball_root}"])
    shutil.copytree(ball_subject, tmp_path / "data" / "prepared" / "ball")
    shutil.rmtree(tmp_path / "data" / "prepared" / "ball" / "gt")
    bare = compose([f"paths.root={tmp_path}", "subject.name=ball", "profile=tiny"])
    with pytest.raises(SmagaError, match="gt: experiment pgi needs a synthetic subject's ground truth"):
        run(bare, Config(rows=["truth"], iterations=10))
