"""The tiny profile's whole `dvc repro` with device=cuda: every stage runs on the GPU and writes its outputs."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

from tests.gpu.conftest import CUDA_ONLY
from tests.helpers import REPO, sh_ok, stages_ran

pytestmark = CUDA_ONLY


def test_tiny_pipeline_on_cuda(tmp_path):
    dest = tmp_path / "repo"
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                           capture_output=True, text=True).stdout.split()
    for rel in files:
        if (REPO / rel).is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / rel, dest / rel)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}", DVC_NO_ANALYTICS="1")
    params = sh_ok([sys.executable, "-m", "smaga.cli", "params", "profile=tiny", "device=cuda"], dest, env)
    (dest / "params.yaml").write_text(params)
    assert yaml.safe_load(params)["device"] == "cuda"
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    sh_ok(["git", "init", "-q"], dest, env)
    sh_ok([*git, "add", "-A"], dest, env)
    sh_ok([*git, "commit", "-qm", "cuda"], dest, env)
    log = sh_ok([sys.executable, "-m", "dvc", "repro"], dest, env)
    stages = set(yaml.safe_load((dest / "dvc.yaml").read_text())["stages"])
    methods = yaml.safe_load(params)["evaluate"]["methods"]
    assert stages_ran(log) == {s for s in stages if s != "evaluate"} | {f"evaluate@{m}" for m in methods}, log[-3000:]
    for method in methods:
        metrics = json.loads((dest / "reports" / "metrics" / "skirt_long" / f"{method}.json").read_text())
        assert metrics["test_pose"]["psnr"] > 0, (method, metrics["test_pose"])
    assert (dest / "reports" / "index.html").is_file()
