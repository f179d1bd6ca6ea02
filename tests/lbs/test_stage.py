"""`smaga train-lbs` end to end on the ball subject: loss falls, renders land where evaluate reads them,
resuming from a checkpoint repeats the uninterrupted run, bad input is reported."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from smaga.stages import run_stage
from smaga.config import compose
from smaga.errors import SmagaError
from smaga.io.images import read_image
from smaga.io.outputs import CHECKPOINT, STATE, work_dir
from smaga.io.subject import PreparedSubject
from smaga.lbs import train as lbs_train
from smaga.lbs.stage import fingerprint
from smaga.template.body import BodyTemplate, save_template, template_file
from tests.helpers.templates import write_root_bound_template

from .conftest import make_ball_root

# threads=1: the shared CI machine runs many jobs; iterations above the tiny profile's so the loss has room
OVERRIDES = ["profile=tiny", "subject.name=ball", "threads=1", "lbs.train.iterations=60", "lbs.train.lr_colors=0.05"]


def _cfg(root: Path, *extra: str):
    return compose([*OVERRIDES, f"paths.root={root}", *extra])


@pytest.fixture(scope="module")
def trained(ball_root: Path) -> Path:
    run_stage("train-lbs", _cfg(ball_root))
    return ball_root


def test_loss_falls_and_renders_have_the_contract_shapes(trained: Path):
    summary = json.loads((trained / "reports" / "stages" / "lbs" / "ball" / "summary.json").read_text())
    hist = summary["l1_history"]
    assert summary["iterations"] == 60 and len(hist) == 12
    assert np.mean(hist[-3:]) < 0.8 * np.mean(hist[:3]), hist
    subject = PreparedSubject(trained / "data" / "prepared" / "ball")
    renders = trained / "data" / "renders" / "ball" / "lbs"
    for name, split in subject.splits().items():
        centres = np.load(renders / name / "centres.npy")
        assert centres.shape == (len(split.frames), summary["gaussians"], 3) and centres.dtype == np.float32
        for cam in split.cameras:
            for t in split.frames:
                assert read_image(renders / name / cam / f"{t:05d}.png", channels=3).shape == (24, 24, 3)
    # the ball's centre is the root translation: the posed Gaussians must follow it
    poses = subject.poses()
    frames = subject.splits()["test_pose"].frames
    got = np.load(renders / "test_pose" / "centres.npy").mean(1)
    np.testing.assert_allclose(got - got[0], poses.transl[frames] - poses.transl[frames[0]], atol=0.03)
    assert (trained / "reports" / "stages" / "lbs" / "ball" / "dvclive" / "metrics.json").is_file()
    assert [p.name for p in (trained / "models" / "lbs" / "ball").iterdir()] == ["checkpoint.pt"]


def _interrupt_at(monkeypatch, iteration: int) -> None:
    """Make train-lbs stop (as a Ctrl-C would) when it reaches `iteration`."""
    real_step = lbs_train.train_step

    def interrupted(model, opt, data, state, cfg, rcfg):
        if state.iteration == iteration:
            raise KeyboardInterrupt
        return real_step(model, opt, data, state, cfg, rcfg)

    monkeypatch.setattr(lbs_train, "train_step", interrupted)


def _work(root: Path) -> list[Path]:
    return sorted((root / "models" / "lbs").glob(".ball.work-*"))


def test_resume_from_checkpoint_equals_uninterrupted_run(trained: Path, ball_subject: Path, tmp_path: Path,
                                                         monkeypatch):  # fmt: skip
    root = make_ball_root(ball_subject, tmp_path)
    _interrupt_at(monkeypatch, 30)  # past the checkpoint at 20 (and densify steps at 20 and 30)
    with pytest.raises(KeyboardInterrupt):
        run_stage("train-lbs", _cfg(root))
    monkeypatch.undo()
    assert not (root / "models" / "lbs" / "ball").exists()  # the resume state is no output
    (work,) = _work(root)
    assert torch.load(work / STATE / CHECKPOINT, weights_only=True)["iteration"] == 20
    run_stage("train-lbs", _cfg(root, "lbs.render_splits=[train]"))
    summary = json.loads((root / "reports" / "stages" / "lbs" / "ball" / "summary.json").read_text())
    assert summary["resumed_from_checkpoint"] and _work(root) == []
    a = torch.load(trained / "models" / "lbs" / "ball" / "checkpoint.pt", weights_only=True)["model"]
    b = torch.load(root / "models" / "lbs" / "ball" / "checkpoint.pt", weights_only=True)["model"]
    assert a.keys() == b.keys()
    for key in a:
        torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, msg=key)
    ck = "models/lbs/ball/checkpoint.pt"  # byte for byte: what `dvc repro` caches does not depend on a kill
    assert (root / ck).read_bytes() == (trained / ck).read_bytes()
    log = "dvclive/plots/metrics/train/l1_mean.tsv"  # the log of the killed run's iterations past 20 is not repeated
    report = "reports/stages/lbs/ball"
    assert (root / report / log).read_bytes() == (trained / report / log).read_bytes()


def test_a_missing_or_faceless_template_is_reported(ball_subject: Path, tmp_path: Path):
    dest = tmp_path / "data" / "prepared" / "ball"
    shutil.copytree(ball_subject, dest)
    with pytest.raises(SmagaError, match="template.npz: missing"):
        run_stage("train-lbs", _cfg(tmp_path))
    t = write_root_bound_template(tmp_path, dest)
    save_template(template_file(tmp_path / "data" / "template" / "ball"),
                  BodyTemplate(t.rest_vertices, np.zeros((0, 3), np.int64), t.weights, t.rest_joints))
    with pytest.raises(SmagaError, match=r"template.npz: faces shape \[0, 3\]"):
        run_stage("train-lbs", _cfg(tmp_path))
    assert not (tmp_path / "models" / "lbs" / "ball" / "checkpoint.pt").exists()


def test_bad_config_value_is_reported(tmp_path: Path):
    with pytest.raises(SmagaError, match="lbs.skinning.mode"):
        run_stage("train-lbs", _cfg(tmp_path, "lbs.skinning.mode=nearst"))


def test_an_interrupted_runs_state_is_not_resumed_once_the_frames_change(trained: Path, tmp_path: Path,
                                                                         monkeypatch):  # fmt: skip
    root = tmp_path / "ws"
    shutil.copytree(trained, root, symlinks=True)
    _interrupt_at(monkeypatch, 30)
    with pytest.raises(KeyboardInterrupt):
        run_stage("train-lbs", _cfg(root, "lbs.render_splits=[train]"))
    monkeypatch.undo()
    (stale,) = _work(root)
    frame = next((root / "data" / "prepared" / "ball" / "frames" / "cam00").iterdir())
    frame.write_bytes(next(p for p in frame.parent.iterdir() if p != frame).read_bytes())  # other pixels
    run_stage("train-lbs", _cfg(root, "lbs.render_splits=[train]"))
    summary = json.loads((root / "reports" / "stages" / "lbs" / "ball" / "summary.json").read_text())
    assert not summary["resumed_from_checkpoint"]
    assert not stale.exists() and _work(root) == []


def test_a_crafted_checkpoint_stops_train_lbs_without_running_its_code(trained: Path, tmp_path: Path):
    from tests.helpers.crafted import crafted_file_runs_code, write_crafted_checkpoint

    assert crafted_file_runs_code(tmp_path)
    root = tmp_path / "ws"
    shutil.copytree(trained, root, symlinks=True)
    model_dir = root / "models" / "lbs" / "ball"
    summary = (root / "reports" / "stages" / "lbs" / "ball" / "summary.json").read_bytes()
    marker = tmp_path / "ran.marker"
    cfg = _cfg(root, "lbs.render_splits=[train]")
    key = fingerprint(cfg, cfg.paths.prepared("ball"), template_file(cfg.paths.template("ball")))
    (work_dir(model_dir, key) / STATE).mkdir(parents=True)
    write_crafted_checkpoint(work_dir(model_dir, key) / STATE / CHECKPOINT, marker)  # what a killed run left
    with pytest.raises(SmagaError, match=r"checkpoint\.pt: unreadable checkpoint \(UnpicklingError") as err:
        run_stage("train-lbs", cfg)
    assert "\n" not in str(err.value) and not marker.exists()
    assert (root / "reports" / "stages" / "lbs" / "ball" / "summary.json").read_bytes() == summary
