"""train-smad end to end on the analytic ball subject: outputs, resume equivalence, training knobs."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

from smaga.stages import run_stage
from smaga.config import compose
from smaga.errors import SmagaError
from smaga.graph.build import build_graph
from smaga.graph.io import graph_path, save_graph
from smaga.io.outputs import CHECKPOINT, STATE
from smaga.io.subject import PreparedSubject
from smaga.smad.data import build_model
from smaga.smad.train import train_clips
from smaga.smad.train import Trainer, fit, window_length
from tests.helpers.smad_scene import ball_gaussians


@pytest.fixture()
def ball_root(tmp_path, ball_subject):
    root = tmp_path / "root"
    shutil.copytree(ball_subject, root / "data" / "prepared" / "ball")
    return root


def _cfg(root, *extra):
    # warmup=0: these tests exercise the rollout windows; the warm-up phase has its own tests below
    cfg = compose(["profile=tiny", f"paths.root={root}", "subject.name=ball", "smad.train.iterations=6",
                   "smad.train.warmup=0", *extra])
    save_graph(graph_path(cfg.paths, "ball"), build_graph(ball_gaussians(), cfg.graph.n_nodes, cfg.graph.k,
                                                          cfg.graph.symmetric, cfg.graph.rho_a_scale))
    return cfg


def test_train_smad_stage_writes_model_log_and_renders(ball_root):
    cfg = _cfg(ball_root)
    run_stage("train-smad", cfg)
    model_dir = ball_root / "models" / "smad" / "ball"
    assert {p.name for p in model_dir.iterdir()} == {"model.pt", "checkpoint.pt"}
    assert [p.name for p in model_dir.parent.iterdir()] == ["ball"]  # no lock, journal or resume folder left
    report = ball_root / "reports" / "stages" / "smad" / "ball"
    summary = json.loads((report / "summary.json").read_text())
    assert summary["iterations"] == 6 and np.isfinite(summary["final_losses"]["total"])
    assert json.loads((report / "dvclive" / "metrics.json").read_text())["step"] == 6
    assert (report / "dvclive" / "plots" / "metrics" / "train" / "rgb.tsv").is_file()
    subject = PreparedSubject(ball_root / "data" / "prepared" / "ball")
    renders = ball_root / "data" / "renders" / "ball" / "smad"
    for name, split in subject.splits().items():
        centres = np.load(renders / name / "centres.npy")
        assert centres.shape == (len(split.frames), summary["nodes"], 3) and np.isfinite(centres).all()
        for cam in split.cameras:
            assert sorted(p.name for p in (renders / name / cam).iterdir()) == [f"{t:05d}.png" for t in split.frames]


def _trainer(cfg):
    subject = PreparedSubject(cfg.paths.prepared("ball"))
    from smaga.graph.io import load_graph

    clips = train_clips(subject, "cpu")
    sim = build_model(cfg.smad, load_graph(graph_path(cfg.paths, "ball")), subject, [c.clip for c in clips], cfg.seed,
                      "cpu")
    return Trainer(cfg.smad, sim, clips, cfg.seed, cfg.render, "test")


def test_resume_equals_uninterrupted_run(ball_root):
    cfg = _cfg(ball_root)
    full = _trainer(cfg)
    h_full = fit(full, ball_root / "full", None, progress=False)
    part = _trainer(cfg)
    fit(part, ball_root / "part", None, stop_after=3, progress=False)
    resumed = _trainer(cfg)  # a fresh process would build this from scratch
    h_rest = fit(resumed, ball_root / "part", None, progress=False)
    assert resumed.iteration == 6 and len(h_rest) == 3
    assert [h["total"] for h in h_rest] == [h["total"] for h in h_full[3:]]
    for (k, a), b in zip(full.sim.state_dict().items(), resumed.sim.state_dict().values()):
        assert torch.equal(a, b), k
    saved = [(ball_root / run / STATE / CHECKPOINT).read_bytes() for run in ("full", "part")]
    assert saved[0] == saved[1]  # byte for byte, resumed or not
    assert h_full[-1]["rgb"] != h_full[0]["rgb"]  # it trained


def test_training_knobs_are_read(ball_root):
    cfg = _cfg(ball_root)
    assert [window_length(cfg.smad, i) for i in (0, 3, 100)] == [1, 3, 3]  # tiny: 1 -> 3 over half of 6
    base = fit(_trainer(cfg), ball_root / "a", None, stop_after=2, progress=False)
    for override in ("smad.train.noise_std=0.5", "smad.train.lr=0.01", "smad.train.grad_clip=1e-6",
                     "smad.lambda_iso=5.0", "smad.lambda_damp=5.0", "smad.train.lr_appearance=0.1"):
        other = fit(_trainer(_cfg(ball_root, override)), ball_root / override, None, stop_after=2,
                    progress=False)
        assert other[-1]["total"] != base[-1]["total"], override


def test_schedule_checkpoint_and_log_knobs_are_read(ball_root, monkeypatch):
    base = fit(_trainer(_cfg(ball_root)), ball_root / "b", None, stop_after=3, progress=False)
    decayed = fit(_trainer(_cfg(ball_root, "smad.train.lr_decay=1e-6")), ball_root / "c", None, stop_after=3,
                  progress=False)
    assert decayed[-1]["total"] != base[-1]["total"]
    saved = []
    monkeypatch.setattr(Trainer, "save", lambda self, path: saved.append(self.iteration))
    fit(_trainer(_cfg(ball_root, "smad.train.checkpoint_every=4")), ball_root / "d", ball_root / "live",
        progress=False)
    assert saved == [4, 6]
    rows = (ball_root / "live" / "plots" / "metrics" / "train" / "total.tsv").read_text().strip().splitlines()
    assert [r.split("\t")[0] for r in rows[1:]] == ["3", "6"]  # tiny profile: log_every=3


def test_initial_skinning_settings_are_read(ball_root):
    a = _trainer(_cfg(ball_root)).sim.skinning_weights()
    b = _trainer(_cfg(ball_root, "smad.bone_sigma=0.5")).sim.skinning_weights()
    c = _trainer(_cfg(ball_root, "smad.bone_k=1")).sim.skinning_weights()
    assert not torch.allclose(a, b) and ((c > 1e-3).sum(-1) == 1).all()


def test_warmup_trains_appearance_with_the_deformer_frozen(ball_root):
    cfg = _cfg(ball_root, "smad.train.warmup=0.5")
    tr = _trainer(cfg)
    assert tr.warmup == 3 and [window_length(cfg.smad, i) for i in (0, 2, 3, 100)] == [1, 1, 1, 3]  # ramp after it
    net0 = [p.detach().clone() for p in tr.sim.network_parameters()]
    dc0 = tr.sim.base_dc.detach().clone()
    hist = fit(tr, ball_root / "w", None, stop_after=3, progress=False)
    assert all(set(h) == {"rgb", "total", "grad_norm", "window"} for h in hist)  # no rollout terms
    assert all(torch.equal(a, b) for a, b in zip(net0, tr.sim.network_parameters()))  # networks untouched
    assert not torch.equal(dc0, tr.sim.base_dc)  # the node Gaussians learned
    assert all(torch.equal(c.r, torch.zeros_like(c.r)) for c in tr.cursors)  # no rollout state yet
    hist = fit(tr, ball_root / "w", None, progress=False)
    assert tr.iteration == 6 and "iso" in hist[-1]  # then the rollout windows


def test_gaussian_learning_rates_and_mobility_are_read(ball_root):
    base = fit(_trainer(_cfg(ball_root, "smad.train.warmup=0.5")), ball_root / "g", None, stop_after=2,
               progress=False)
    for override in ("smad.train.lr_colour=0.5", "smad.train.lr_opacity=0.5", "smad.train.lr_scale=0.5",
                     "smad.train.lr_rotation=0.5", "smad.train.lr_position=0.5"):
        other = fit(_trainer(_cfg(ball_root, "smad.train.warmup=0.5", override)), ball_root / override,
                    None, stop_after=2, progress=False)
        assert other[-1]["total"] != base[-1]["total"], override
    fixed = _trainer(_cfg(ball_root, "smad.learn_gaussians=false", "smad.learn_positions=false")).sim
    assert fixed.gaussian_parameters() == {} and "base_dc" in dict(fixed.named_buffers())
    assert fixed.x_offset is None and torch.equal(fixed.x_nodes(), fixed.x_rest)
    gate = _trainer(_cfg(ball_root, "smad.mobility_init=0.3")).sim.mobility()
    assert gate.shape == (len(gate), 1) and torch.allclose(gate, torch.full_like(gate, 0.3))
    assert _trainer(_cfg(ball_root, "smad.mobility=false")).sim.mobility() is None


def test_dynamics_parameters_decay_over_the_dynamics_phase_only(ball_root):
    """Networks, codes and the physics group start the rollout windows at their full learning rate (on the whole
    run's schedule they would start it at lr_decay^warmup); the node Gaussians decay over every iteration."""
    cfg = _cfg(ball_root, "smad.train.warmup=0.5", "smad.train.lr_physics=0.07", "smad.train.lr_decay=0.01")
    tr = _trainer(cfg)
    fit(tr, ball_root / "s", None, stop_after=tr.warmup, progress=False)
    lr_of = {id(p): g["lr"] for g in tr.optim.param_groups for p in g["params"]}
    assert lr_of[id(tr.sim.mobility_logit)] == pytest.approx(0.07)
    assert lr_of[id(tr.sim.log_k_pin)] == pytest.approx(0.07)
    assert lr_of[id(tr.sim.codes)] == pytest.approx(cfg.smad.train.lr_appearance)
    assert lr_of[id(tr.sim.network_parameters()[0])] == pytest.approx(cfg.smad.train.lr)
    assert lr_of[id(tr.sim.base_dc)] == pytest.approx(cfg.smad.train.lr_colour * 0.01**0.5)


def test_warmup_fits_the_trajectory_and_the_windows_learn_it(ball_root):
    cfg = _cfg(ball_root, "smad.train.warmup=0.5", "smad.train.trajectory_knots=2", "smad.train.lr_trajectory=0.01")
    tr = _trainer(cfg)
    net0 = [p.detach().clone() for p in tr.sim.network_parameters()]
    hist = fit(tr, ball_root / "t", None, stop_after=3, progress=False)
    assert all({"rgb", "iso", "damp", "total"} <= set(h) and "traj" not in h for h in hist)
    assert all(torch.equal(a, b) for a, b in zip(net0, tr.sim.network_parameters()))  # deformer frozen
    moved = [k.detach().clone() for k in tr.traj.free]
    assert any(k.abs().max() > 0 for k in moved)  # the free trajectory learned
    hist = fit(tr, ball_root / "t", None, progress=False)
    assert all("traj" in h and h["traj"] > 0 for h in hist[-3:])  # windows chase it ...
    assert all(torch.equal(a, b) for a, b in zip(moved, tr.traj.free))  # ... and do not move it
    resumed = _trainer(cfg)
    resumed.try_resume(ball_root / "t" / STATE / CHECKPOINT)
    assert all(torch.equal(a, b) for a, b in zip(moved, resumed.traj.free))  # in the checkpoint
    off = fit(_trainer(_cfg(ball_root, "smad.train.warmup=0.5", "smad.train.trajectory_knots=2",
                            "smad.train.lambda_traj=0")), ball_root / "u", None, progress=False)
    assert off[-1]["total"] != hist[-1]["total"]  # lambda_traj is read


def test_the_resume_key_follows_the_frames_and_the_graph(ball_root):
    from smaga.smad.stage import fingerprint

    cfg = _cfg(ball_root)
    subject_root, graph = ball_root / "data" / "prepared" / "ball", graph_path(cfg.paths, "ball")
    key = fingerprint(cfg, [graph, subject_root])
    assert fingerprint(cfg, [graph, subject_root]) == key
    frame = next((subject_root / "frames" / "cam00").iterdir())
    frame.write_bytes(next(p for p in frame.parent.iterdir() if p != frame).read_bytes())
    changed = fingerprint(cfg, [graph, subject_root])
    assert changed != key
    graph.write_bytes(graph.read_bytes() + b"\0")
    assert fingerprint(cfg, [graph, subject_root]) not in (key, changed)


def test_a_crafted_checkpoint_stops_the_stage_without_running_its_code(ball_root, tmp_path):
    from tests.helpers.crafted import crafted_file_runs_code, write_crafted_checkpoint

    assert crafted_file_runs_code(tmp_path)
    path, marker = ball_root / "t.pt", tmp_path / "ran.marker"
    write_crafted_checkpoint(path, marker)
    with pytest.raises(SmagaError, match=r"t\.pt: unreadable checkpoint \(UnpicklingError") as err:
        _trainer(_cfg(ball_root)).try_resume(path)
    assert "\n" not in str(err.value) and not marker.exists()
