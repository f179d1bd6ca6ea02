"""`smaga experiment headroom`'s parts against closed forms: rigid fits, the node motion, the mode mixing, the refit;
its flags, its Config and the `smaga experiment` registry."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from smaga.experiments.cli import EXPERIMENTS
from smaga.experiments.cli import main as experiment_main
from smaga.experiments.headroom import (MODES, Appearance, Config, SurfaceMotion, fit, kabsch, mix, node_errors,
                                       parse_args, parse_mode, run)
from smaga.config import compose
from smaga.errors import SmagaError
from tests.helpers import look_at_camera


@pytest.fixture(autouse=True)
def _one_thread(one_thread):
    yield


def test_kabsch_recovers_rigid_maps():
    rng = np.random.default_rng(0)
    P = rng.normal(size=(5, 8, 3))
    R = Rotation.random(5, random_state=1).as_matrix()
    t = rng.normal(size=(5, 3))
    Rf, tf = kabsch(P, np.einsum("mij,mkj->mki", R, P) + t[:, None])
    np.testing.assert_allclose(Rf, R, atol=1e-10)
    np.testing.assert_allclose(tf, t, atol=1e-10)
    # a mirrored target still gets a proper rotation
    Rm, _ = kabsch(P, P * np.array([1.0, 1.0, -1.0]))
    np.testing.assert_allclose(np.linalg.det(Rm), 1.0, atol=1e-10)


def test_nodes_follow_a_rigidly_moving_surface_and_are_labelled_by_their_nearest_vertex():
    rng = np.random.default_rng(2)
    body, garment = rng.normal(size=(1, 40, 3)), rng.normal(size=(1, 30, 3)) + 3.0
    R, t = Rotation.from_rotvec([0.3, -0.5, 0.9]).as_matrix(), np.array([0.2, 1.0, -0.4])
    moved = lambda x: x @ R.T + t  # noqa: E731
    body, garment = np.concatenate([body, moved(body)]), np.concatenate([garment, moved(garment)])
    x0 = np.concatenate([body[0, :5] + 0.01, garment[0, :4] - 0.01])
    motion = SurfaceMotion.attach(x0, body, garment, canonical=0, k=4)
    np.testing.assert_allclose(motion.at(1), moved(x0), atol=1e-9)
    np.testing.assert_allclose(motion.at(0), x0, atol=1e-9)
    assert motion.garment.tolist() == [False] * 5 + [True] * 4


def test_modes_mix_node_groups():
    model, gt = torch.zeros(3, 3), torch.ones(3, 3)
    garment = torch.tensor([False, True, False])
    assert mix("model", model, gt, garment).sum() == 0 and mix("gt", model, gt, garment).sum() == 9
    assert mix("gt_body", model, gt, garment)[:, 0].tolist() == [1.0, 0.0, 1.0]
    assert mix("gt_garment", model, gt, garment)[:, 0].tolist() == [0.0, 1.0, 0.0]
    with pytest.raises(SmagaError, match="unknown mode 'gt_hair'"):
        mix("gt_hair", model, gt, garment)


def test_a_share_moves_the_group_part_of_the_way_and_the_errors_shrink_with_it():
    gen = torch.Generator().manual_seed(0)
    model, gt = torch.randn(6, 3, generator=gen), torch.randn(6, 3, generator=gen)
    garment = torch.tensor([True, True, True, False, False, False])
    half = mix("gt_garment@0.25", model, gt, garment)
    torch.testing.assert_close(half[:3], 0.75 * model[:3] + 0.25 * gt[:3])
    torch.testing.assert_close(half[3:], model[3:])
    torch.testing.assert_close(mix("gt_body@1", model, gt, garment), mix("gt_body", model, gt, garment))
    full = node_errors([model], [gt], garment)
    part = node_errors([half], [gt], garment)
    assert part["garment_mm"] == pytest.approx(0.75 * full["garment_mm"], rel=1e-5)
    assert part["body_mm"] == pytest.approx(full["body_mm"], rel=1e-6)
    # a median over frames and nodes, in millimetres
    two = node_errors([gt + torch.tensor([0.001, 0.0, 0.0]), gt + torch.tensor([0.0, 0.003, 0.0])], [gt, gt], garment)
    assert two["garment_mm"] == pytest.approx(1.0, rel=1e-4) and two["body_mm"] == pytest.approx(1.0, rel=1e-4)
    assert parse_mode("model") == ("model", 1.0) and parse_mode("gt@0.5") == ("gt", 0.5)
    for bad in ("gt@0", "gt@1.5", "gt@half", "gt@"):
        with pytest.raises(SmagaError, match="share after '@'"):
            parse_mode(bad)


def test_the_refit_recovers_the_colours_of_a_target_rendered_with_them():
    cam = look_at_camera(np.array([0.0, -3.0, 0.0]), np.zeros(3), 24)
    vm = torch.tensor(cam.w2c, dtype=torch.float32)[None]
    K = torch.tensor(cam.K, dtype=torch.float32)[None]
    gen = torch.Generator().manual_seed(0)
    means = (torch.rand(60, 3, generator=gen) - 0.5) * 0.8
    quats = torch.tensor([[1.0, 0.0, 0.0, 0.0]]).expand(60, 4)
    scales, opac = torch.full((60, 3), 0.06), torch.full((60,), 0.8)
    truth = Appearance(torch.rand(60, 3, generator=gen), opac, scales)
    with torch.no_grad():
        target = truth.render(means, quats, vm, K, 24, 24, None)
    guess = Appearance(torch.full((60, 3), 0.5), opac, scales)
    with torch.no_grad():
        start = float((guess.render(means, quats, vm, K, 24, 24, None) - target).abs().mean())
    last = fit(guess, [(means, quats, vm, K, target)], 24, 24, None, epochs=150, seed=0)
    assert last < 0.2 * start, (start, last)


def test_run_needs_ground_truth_and_a_trained_model(tmp_path, ball_subject):
    import shutil

    shutil.copytree(ball_subject, tmp_path / "data" / "prepared" / "ball")
    cfg = compose(["profile=tiny", f"paths.root={tmp_path}", "subject.name=ball"])
    with pytest.raises(SmagaError, match="model.pt: no trained model"):
        run(cfg, Config(modes=["gt"], epochs=1))
    with pytest.raises(SmagaError, match="unknown mode"):
        run(cfg, Config(modes=["nope"], epochs=1))
    shutil.rmtree(tmp_path / "data" / "prepared" / "ball" / "gt")
    with pytest.raises(SmagaError, match="ground truth"):
        run(cfg, Config(modes=["gt"], epochs=1))


def test_flags_parse_into_the_config_and_bad_ones_fail_before_any_work():
    assert parse_args([]) == Config() and Config().modes == list(MODES)
    exp = parse_args(["--modes", "gt,gt_garment@0.5", "--epochs", "2", "--k", "4", "--threads", "1", "--json",
                      "paths.root=/x", "subject=dress"])
    assert exp == Config(modes=["gt", "gt_garment@0.5"], epochs=2, k=4, threads=1, json=True,
                         overrides=["paths.root=/x", "subject=dress"])
    for argv, match in ((["--epochs", "0"], "must be positive"), (["--modes", "gt@2"], "share after '@'")):
        with pytest.raises(SmagaError, match=match):
            experiment_main(["headroom", *argv])


def test_the_registry_lists_every_experiment_and_rejects_an_unknown_one(capsys):
    assert set(EXPERIMENTS) == {"pgi", "warp", "distill", "headroom", "dynamics"}
    experiment_main([])
    out = capsys.readouterr().out
    assert all(f"  {name}" in out for name in EXPERIMENTS)
    assert "a trained SMAD model's nodes moved by the ground-truth motion" in out  # headroom's docstring
    with pytest.raises(SmagaError, match="unknown experiment 'nope'; known: pgi, warp, distill, headroom, dynamics"):
        experiment_main(["nope"])
