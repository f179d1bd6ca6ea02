"""A workspace for real ablation rows: the analytic ball subject plus canonical Gaussians on the ball."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from smaga.config import SmagaConfig, compose
from smaga.io.ply import GaussianPly, write_ply
from tests.helpers import REPO
from tests.helpers.smad_scene import ball_gaussians

# the ball has no garment or skeleton worth ablating: these rows measure nothing, they exercise the code path
TINY = ["profile=tiny", "subject.name=ball", "evaluate.lpips=off"]


def write_canonical(root: Path, n: int = 300) -> Path:
    """Canonical Gaussians of the ball (what `smaga distill` would write) under root/data/canonical/ball/."""
    g = ball_gaussians(n)
    path = root / "data" / "canonical" / "ball" / "gaussians.ply"
    write_ply(path, GaussianPly(means=g.means.astype(np.float32), sh_dc=g.colours_dc,
                                sh_rest=np.zeros((n, 0, 3), np.float32), opacity_logits=g.opacity_logit,
                                log_scales=g.log_scales, quats=g.quats))
    return path


def populate(root: Path, ball_subject: Path) -> Path:
    """root/data/prepared/ball and root/data/canonical/ball: the inputs of every row."""
    shutil.copytree(ball_subject, root / "data" / "prepared" / "ball")
    write_canonical(root)
    return root


def tiny_cfg(root: Path, *extra: str) -> SmagaConfig:
    return compose([*TINY, f"paths.root={root}", *extra])


def stage_blocks() -> dict:
    """The ablation stages of pipelines/ablations/dvc.yaml, re-rooted (no wdir) for a repo of their own."""
    stages = yaml.safe_load((REPO / "pipelines" / "ablations" / "dvc.yaml").read_text())["stages"]
    stages["ablate"]["do"].pop("wdir")
    stages["ablation-tables"].pop("wdir")
    return stages


def dvc_metrics(repo: Path, env: dict[str, str]) -> dict[str, dict]:
    """`dvc metrics show --json` of the workspace: {file: its metrics}, for the files that exist."""
    proc = subprocess.run([sys.executable, "-m", "dvc", "metrics", "show", "--json"], cwd=repo, env=env,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    shown = json.loads(proc.stdout)
    return {Path(f).as_posix(): d["data"] for doc in shown.values() for f, d in doc["data"].items() if "data" in d}


@pytest.fixture()
def ball_root(tmp_path, ball_subject) -> Path:
    return populate(tmp_path / "root", ball_subject)
