"""`smaga experiment dynamics`: the pendulum prior against closed forms and against a known pendulum it must
recover, the true rollout state, the scoring, the flags, and a whole run on the ball subject."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
import torch

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.experiments.cli import main as experiment_main
from smaga.experiments.dynamics import Config, node_errors, parse_args, run, score
from smaga.experiments.dynamics_fit import Motion, PendulumPrior, fit_prior, true_state
from smaga.io.ply import GaussianPly, write_ply
from tests.helpers.smad_scene import ball_gaussians, make_sim, small_config, spin_driving


@pytest.fixture(autouse=True)
def _one_thread(one_thread):
    yield


def test_the_pendulum_settles_at_the_closed_form_and_rings_at_its_frequency():
    prior = PendulumPrior(2, hz=1.5, zeta=0.1)
    with torch.no_grad():
        prior.gain.copy_(torch.tensor([0.8, 0.0]))
    a = torch.zeros(3000, 2, 3)
    a[:, :, 0] = 4.0  # a constant root-frame acceleration: a settled node sits at -g a / k
    r = prior.rollout(a, 1.0 / 300).detach()
    k = (2 * math.pi * 1.5) ** 2
    assert float(r[-1, 0, 0]) == pytest.approx(-0.8 * 4.0 / k, rel=2e-3)
    assert float(r[:, 1].abs().max()) == 0.0  # no share of the inertia: the node stays on its driving position
    # the free ringing of the underdamped step response: the damped frequency of the closed form
    x = r[:, 0, 0].numpy() + 0.8 * 4.0 / k
    crossings = np.flatnonzero(np.diff(np.sign(x)) != 0)
    period = 2 * np.mean(np.diff(crossings)) / 300
    assert 1 / period == pytest.approx(1.5 * math.sqrt(1 - 0.1**2), rel=0.02)


def test_the_prior_fit_recovers_a_known_pendulum():
    T, M = 240, 3
    t = torch.arange(T, dtype=torch.float32)[:, None, None] / 30
    a = torch.cat([torch.sin(2.3 * t + p) * 3 + torch.sin(5.1 * t) for p in (0.0, 1.0, 2.0)], -1).expand(T, M, 3)
    truth = PendulumPrior(M, hz=1.1, zeta=0.25)
    with torch.no_grad():
        truth.gain.copy_(torch.tensor([1.0, 0.6, 0.3]))
        target = truth.rollout(a, 1 / 30)
    m = Motion("train", "a", spin_driving(T), torch.zeros(T, M, 3), torch.ones(T, dtype=torch.bool), target, a)
    prior, info = fit_prior([m], hz=0.7, zeta=0.3, iterations=400)
    torch.testing.assert_close(prior.gain.detach(), truth.gain.detach(), atol=0.03, rtol=0.05)
    k = prior.stiffness().detach().sqrt() / (2 * math.pi)
    torch.testing.assert_close(k, torch.full((M,), 1.1), atol=0.05, rtol=0.0)
    assert info["fit_rmse_mm"] < 0.05 * 1000 * float(target.norm(dim=-1).mean())


def test_the_true_state_holds_the_finite_difference_history_newest_first():
    sim = make_sim(small_config(tau_v=3))
    T, M = 6, sim.n_nodes
    frames = torch.arange(T, dtype=torch.float32)
    r = (frames**2)[:, None, None] * torch.ones(T, M, 3) * 0.01  # r = 0.01 t^2 in every axis
    m = Motion("train", "a", spin_driving(T), torch.zeros(T, M, 3), torch.ones(T, dtype=torch.bool), r, r)
    s = true_state(sim, m, 2)
    dt = m.drv.dt
    torch.testing.assert_close(s.r, r[2])
    torch.testing.assert_close(s.u, (r[2] - r[1]) / dt)
    expected = torch.stack([(r[2] - r[1]) / dt, (r[1] - r[0]) / dt, torch.zeros(M, 3)], 1)  # before frame 0: rest
    torch.testing.assert_close(s.hist, expected)
    assert s.frame == 2


def test_scores_are_medians_on_scored_frames_and_shares_of_skinnings():
    T, M = 4, 4
    garment = torch.tensor([True, True, False, False])
    target = torch.zeros(T, M, 3)
    target[..., 0] = 0.010  # every node 10 mm from its driving position
    scored = torch.tensor([False, True, True, True])
    m = Motion("test_pose", "x", spin_driving(T), torch.zeros(T, M, 3), scored, target, target)
    half = target * 0.5
    half[0] = 5.0  # an unscored frame far off: left out
    rows = score({"skinning": [torch.zeros_like(target)], "prior": [half]}, [m], garment)
    assert rows["skinning"]["test_pose_garment_mm"] == pytest.approx(10.0)
    assert rows["prior"]["test_pose_garment_mm"] == pytest.approx(5.0)
    assert rows["prior"]["test_pose_garment_vs_skinning"] == pytest.approx(0.5)
    assert rows["prior"]["test_pose_max_residual_mm"] == pytest.approx(1000 * 5.0 * math.sqrt(3), rel=1e-6)
    g, b = node_errors(half, target, scored, garment)
    assert g.shape == (6,) and b.shape == (6,)


def test_flags_parse_and_bad_ones_fail_before_any_work():
    assert parse_args([]) == Config()
    exp = parse_args(["--learners", "gnn", "--iterations", "5", "--window", "4", "--prior-hz", "1.0", "graph.n_nodes=9"])
    assert exp.learners == ["skinning", "gnn"] and exp.iterations == 5 and exp.window == 4
    assert exp.prior_hz == 1.0 and exp.overrides == ["graph.n_nodes=9"]
    for argv, match in ((["--window", "0"], "must be positive"), (["--learners", "ridge"], "unknown learner 'ridge'"),
                        (["--prior-hz", "-1"], "prior-hz")):
        with pytest.raises(SmagaError, match=match):
            experiment_main(["dynamics", *argv])


def test_a_run_on_the_ball_fits_every_learner_and_scores_every_split(tmp_path, ball_subject):
    shutil.copytree(ball_subject, tmp_path / "data" / "prepared" / "ball")
    cfg = compose(["profile=tiny", f"paths.root={tmp_path}", "subject.name=ball", "graph.n_nodes=40", "graph.k=4"])
    exp = Config(iterations=3, window=2, prior_iterations=3, k=4)
    with pytest.raises(SmagaError, match="gaussians.ply"):
        run(cfg, exp)
    g = ball_gaussians()
    write_ply(cfg.paths.canonical("ball") / "gaussians.ply", GaussianPly(
        means=g.means.astype(np.float32), sh_dc=g.colours_dc, sh_rest=np.zeros((len(g.means), 0, 3), np.float32),
        opacity_logits=g.opacity_logit, log_scales=g.log_scales, quats=g.quats))
    res = run(cfg, exp)
    assert set(res["learners"]) == {"skinning", "prior", "gnn"}
    for row in res["learners"].values():
        for s in ("train", "test_pose", "ood"):
            assert np.isfinite(row[f"{s}_garment_mm"]) and np.isfinite(row[f"{s}_max_residual_mm"])
    assert res["learners"]["skinning"]["test_pose_garment_vs_skinning"] == 1.0
    assert res["learners"]["skinning"]["test_pose_max_residual_mm"] == 0.0
    assert 0 < res["nodes"]["garment"] < res["nodes"]["total"] <= 40
    shutil.rmtree(tmp_path / "data" / "prepared" / "ball" / "gt")
    with pytest.raises(SmagaError, match="ground truth"):
        run(cfg, exp)
