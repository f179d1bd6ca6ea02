"""outputs: the resume folder of a training run (keyed by its fingerprint, apart from the outputs), its
checkpoint and log saved as a unit, and the stage's outputs published together under the lock."""

from __future__ import annotations

from pathlib import Path

import pytest

from smaga.io.outputs import CHECKPOINT, STATE, restore_log, save_state, save_torch, stage_outputs, work_dir


def _log_row(log: Path, row: str) -> None:
    log.mkdir(parents=True, exist_ok=True)
    with open(log / "loss.tsv", "a") as f:
        f.write(row + "\n")


def test_a_resumed_log_is_the_log_as_of_its_checkpoint(tmp_path: Path):
    work, log = tmp_path / "work", tmp_path / "work" / "live"
    _log_row(log, "step\tloss")
    _log_row(log, "10\t0.5")
    save_state(work, lambda path: path.write_text("at 10"), log)
    _log_row(log, "20\t0.4")  # logged, then killed before the next checkpoint
    restore_log(work, log)
    assert (work / STATE / CHECKPOINT).read_text() == "at 10"
    assert (log / "loss.tsv").read_text() == "step\tloss\n10\t0.5\n"


def test_a_failed_checkpoint_write_keeps_the_previous_state(tmp_path: Path):
    work = tmp_path / "work"
    save_state(work, lambda path: path.write_text("one"), None)

    def broken(path: Path) -> None:
        path.write_text("half")
        raise OSError("disk full")

    with pytest.raises(OSError):
        save_state(work, broken, None)
    assert (work / STATE / CHECKPOINT).read_text() == "one"


def test_a_run_publishes_model_and_renders_together_and_drops_only_its_resume_folder(tmp_path: Path):
    model, renders = tmp_path / "models" / "smad" / "ball", tmp_path / "data" / "renders" / "ball" / "smad"
    stale = work_dir(model, "0ld")
    stale.mkdir(parents=True)
    with stage_outputs("train-smad", model, renders) as outs:
        work = outs.work("abc")
        assert work == work_dir(model, "abc") and work.is_dir() and not stale.exists()  # other configs' state
        with outs.publish() as (m, r):
            (m / "model.pt").write_text("m")
            (r / "centres.npy").write_text("r")
    assert (model / "model.pt").read_text() == "m" and (renders / "centres.npy").read_text() == "r"
    assert sorted(p.name for p in model.parent.iterdir()) == ["ball"]  # no lock, journal or resume folder
    assert sorted(p.name for p in renders.parent.iterdir()) == ["smad"]


def test_saved_bytes_depend_on_values_not_on_which_strings_are_one_object(tmp_path: Path):
    import torch

    name = "".join(["me", "ans"])  # equal to "means", another object
    shared = {"state": {"means": torch.zeros(2)}, "groups": [{"name": "means", "lr": 0.1}]}
    loaded = {"state": {"means": torch.zeros(2)}, "groups": [{"name": name, "lr": 0.1}]}
    save_torch(tmp_path / "a.pt", shared)
    save_torch(tmp_path / "b.pt", loaded)
    assert (tmp_path / "a.pt").read_bytes() == (tmp_path / "b.pt").read_bytes()
