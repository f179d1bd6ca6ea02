"""Rows through Hydra's real multirun with the submitit launcher (the SLURM path, run locally)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from smaga.config import conf_dir
from tests.ablations.conftest import TINY


def _smaga(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
    return subprocess.run([sys.executable, "-m", "smaga.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=600)


def _multirun(root: Path, rows: str, launcher: str = "submitit_local") -> subprocess.CompletedProcess:
    return _smaga(["ablate", "-m", f"hydra/launcher={launcher}", *TINY, f"paths.root={root}",
                   "hydra.launcher.timeout_min=10", f"ablations.row={rows}"], root)


@pytest.mark.slow  # a whole tiny row in a submitit job: ~3 min; the failing-sweep test below covers the launcher
def test_submitit_local_runs_a_row(ball_root):
    proc = _multirun(ball_root, "C0")
    assert proc.returncode == 0, proc.stderr[-3000:]
    row = json.loads((ball_root / "data" / "ablations" / "ball" / "C0" / "row.json").read_text())
    assert row["method"] == "ablate_C0" and set(row["seconds"]) == {"graph", "train-smad", "evaluate"}
    # the job really went through submitit: its pickled result sits in the sweep's submitit folder
    assert list((ball_root / "multirun" / ".submitit").glob("*/*_result.pkl"))


def test_a_failing_row_fails_the_sweep(ball_root):
    proc = _multirun(ball_root, "Z9")
    assert proc.returncode != 0 and "'Z9' is not a row" in proc.stdout + proc.stderr


def test_slurm_launcher_config_composes():
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        cfg = compose("config", overrides=["hydra/launcher=ablation_slurm"], return_hydra_config=True)
    launcher = cfg.hydra.launcher
    assert launcher["_target_"].endswith("SlurmLauncher") and launcher.gpus_per_node == 1
    assert launcher.max_num_timeout == 3  # a requeued row resumes (tests/ablations/test_resume.py)


@pytest.mark.slow
def test_submitit_local_sweeps_several_rows(ball_root):
    proc = _multirun(ball_root, "A0,B0,MLP")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert {p.name for p in (ball_root / "data" / "ablations" / "ball").iterdir()} == {"A0", "B0", "MLP"}
