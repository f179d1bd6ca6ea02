"""`smaga bench pgi`: the 4D NeRF trained through the ground truth's deformation, beside the pipeline's own path."""

import json
import shutil

import numpy as np
import pytest
import torch

from smaga.bench.cli import main as bench_main
from smaga.bench.pgi import fit_truth, run
from smaga.cli import run_stage
from smaga.config import compose
from smaga.errors import SmagaError
from smaga.nerf4d.model import FieldSpec, NeRF4D
from tests.bench.test_warp import T, _still_skeleton, _swinging_vertices, _views
from tests.nerf4d.ball import make_spinning_ball


def test_fit_truth_carries_the_swing_and_freezes_the_residual():
    model = NeRF4D(FieldSpec([8], 2, 8, T, 8), np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.0]), n_times=T)
    verts, swing = _swinging_vertices()
    err = fit_truth(model, _still_skeleton(), _views(), [verts], w_tv=1.0, w_time=1.0, iterations=300, lr=0.02)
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


@pytest.fixture(scope="module")
def ball_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench_pgi")
    make_spinning_ball(root)
    return root


def test_learned_row_is_the_pipeline_and_truth_row_keeps_its_residual(ball_root, capsys):
    overrides = [f"paths.root={ball_root}", "subject.name=ball", "profile=tiny"]
    cfg = compose(overrides)
    run_stage("nerf4d", cfg)
    run_stage("distill", cfg)
    stage = json.loads((ball_root / "data" / "canonical" / "ball" / "pgi_metrics.json").read_text())
    capsys.readouterr()
    bench_main(["warp", "--stride", "6", "--iterations", "5", "--threads", "1", "--json", *overrides])
    warped = json.loads(capsys.readouterr().out)
    bench_main(["pgi", "--rows", "learned,truth,started", "--threads", "1", "--iterations", "50", "--json", *overrides])
    res = json.loads(capsys.readouterr().out)
    assert set(res) == {"learned", "truth", "started"}
    for key in ("coverage_gaussians", "precision_gaussians", "n_gaussians"):
        # the same seed, hull, schedule and distillation as `smaga nerf4d` + `smaga distill`
        assert res["learned"][key] == stage[key], key
    assert res["learned"]["silhouette_iou"] == pytest.approx(stage["silhouette_iou"], abs=1e-12)
    for part in ("garment", "body"):  # the learned row's warp error is `smaga bench warp`'s on the stage's checkpoint
        for q in ("median_cm", "p90_cm"):
            assert res["learned"][f"warp_{part}_{q}"] == pytest.approx(warped[part]["residual"][q], rel=1e-5)
    assert res["learned"]["residual_moved_cm"] > 0  # the pipeline's residual trains
    assert res["truth"]["residual_moved_cm"] == 0.0  # the truth's is frozen
    assert res["started"]["residual_moved_cm"] > 0  # started at the truth's fit, then trained
    assert res["started"]["truth_fit_median_cm"] == res["truth"]["truth_fit_median_cm"]
    assert res["started"]["warp_garment_median_cm"] != res["truth"]["warp_garment_median_cm"]
    assert "truth_fit_median_cm" in res["truth"] and "truth_fit_median_cm" not in res["learned"]
    for row in res.values():
        assert 0 <= row["coverage_gaussians"] <= 1 and 0 <= row["precision_gaussians"] <= 1
        terms = {k: v for k, v in row.items() if k.startswith("objective_") and k != "objective_total"}
        assert terms["objective_rgb"] > 0 and terms["objective_alpha"] > 0
        assert row["objective_total"] == pytest.approx(sum(terms.values()), rel=1e-6)  # float32 sums


def test_bench_pgi_checks_its_arguments_and_needs_ground_truth(tmp_path, ball_root, ball_subject):
    cfg = compose([f"paths.root={ball_root}", "subject.name=ball", "profile=tiny"])
    with pytest.raises(SmagaError, match="--rows learned,oracle: expected some of learned,truth,started"):
        run(cfg, ["learned", "oracle"], iterations=10)
    with pytest.raises(SmagaError, match="--iterations must be positive"):
        run(cfg, ["truth"], iterations=0)
    shutil.copytree(ball_subject, tmp_path / "data" / "prepared" / "ball")
    shutil.rmtree(tmp_path / "data" / "prepared" / "ball" / "gt")
    bare = compose([f"paths.root={tmp_path}", "subject.name=ball", "profile=tiny"])
    with pytest.raises(SmagaError, match="gt: bench pgi needs a synthetic subject's ground truth"):
        run(bare, ["truth"], iterations=10)
