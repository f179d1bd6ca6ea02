"""DVC caching of the rows in a temporary git repo: a second repro does nothing, editing one row reruns only it.

The repo gets the ablation stages (pipelines/ablations/dvc.yaml, re-rooted) and two real tiny rows
on the ball subject; the inputs (prepared subject, canonical Gaussians) are files in place, not DVC stages.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.ablations.conftest import TINY, dvc_metrics, populate, stage_blocks
from tests.helpers import REPO, sh_ok, stages_ran

ROWS = ("A4", "C0")


@pytest.fixture()
def repo(tmp_path, ball_subject) -> tuple[Path, dict[str, str]]:
    dest = tmp_path / "repo"
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                           capture_output=True, text=True).stdout.split()
    for rel in files:
        if rel.startswith(("src/", "conf/", ".dvc/")) or rel in ("pyproject.toml", ".dvcignore"):
            if (REPO / rel).is_file():
                (dest / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(REPO / rel, dest / rel)
    (dest / ".gitignore").write_text("/data/\n/reports/\n*.tmp-*\n__pycache__/\n")
    (dest / "dvc.yaml").write_text(yaml.safe_dump({"stages": stage_blocks()}, sort_keys=False))
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}", DVC_NO_ANALYTICS="1")
    params = yaml.safe_load(sh_ok([sys.executable, "-m", "smaga.cli", "params", *TINY], dest, env))
    params["ablations"]["rows"] = {k: params["ablations"]["rows"][k] for k in ROWS}
    (dest / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    populate(dest, ball_subject)
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    sh_ok(["git", "init", "-q"], dest, env)
    sh_ok([*git, "add", "-A"], dest, env)
    sh_ok([*git, "commit", "-qm", "ablations"], dest, env)
    return dest, env


@pytest.mark.slow  # three real rows through `dvc repro` subprocesses: minutes on a loaded 2-core machine
def test_rows_are_cached_and_rerun_alone(repo):
    dest, env = repo
    dvc = [sys.executable, "-m", "dvc"]
    # the tables stage sits downstream of every row (its dep is the folder holding the rows' outputs)
    dag = sh_ok([*dvc, "dag", "--dot", "ablation-tables"], dest, env)
    assert all(f"ablate@{r}" in dag for r in ROWS), dag
    first = sh_ok([*dvc, "repro", "--glob", "ablate@*"], dest, env)
    assert stages_ran(first) == {f"ablate@{r}" for r in ROWS}, first[-2000:]
    assert (dest / "data" / "ablations" / "ball" / "C0" / "row.json").is_file()
    assert stages_ran(sh_ok([*dvc, "repro", "--glob", "ablate@*"], dest, env)) == set()
    params = yaml.safe_load((dest / "params.yaml").read_text())
    params["ablations"]["rows"]["C0"]["smad"]["bone_sigma"] = 0.12
    (dest / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    again = sh_ok([*dvc, "repro", "--glob", "ablate@*"], dest, env)
    assert stages_ran(again) == {"ablate@C0"}, again[-2000:]
    row = yaml.safe_load((dest / "data" / "ablations" / "ball" / "C0" / "row.json").read_text())
    assert row["smad"]["bone_sigma"] == 0.12


SWEEP = ("A4", "C0")


# not slow-marked, though about 2 min on a quiet 2-core machine: CI shows that a sweep lands in DVC
def test_a_sweep_lands_in_dvc_after_the_documented_commit(repo):
    """docs/ablations.md, "On a cluster": the sweep writes each row where its stage expects it, `dvc commit` of
    those stages records them, and then nothing reruns them; `dvc metrics show` lists each row's metrics."""
    dest, env = repo
    dvc = [sys.executable, "-m", "dvc"]
    sweep = sh_ok([sys.executable, "-m", "smaga.cli", "ablate", "-m", "hydra/launcher=submitit_local", *TINY,
                   "hydra.launcher.timeout_min=10", f"ablations.row={','.join(SWEEP)}"], dest, env)
    assert list((dest / "multirun" / ".submitit").glob("*/*_result.pkl")), sweep[-2000:]  # through submitit
    stages = [f"ablate@{r}" for r in SWEEP]
    assert all(s in sh_ok([*dvc, "status", *stages], dest, env) for s in stages)  # not yet recorded
    sh_ok([*dvc, "commit", "-f", *[f"dvc.yaml:{s}" for s in stages]], dest, env)
    assert "up to date" in sh_ok([*dvc, "status", *stages], dest, env)
    assert stages_ran(sh_ok([*dvc, "repro", "--glob", "ablate@*"], dest, env)) == set()  # nothing reruns
    data = dvc_metrics(dest, env)
    assert set(data) == {f"reports/ablation-metrics/ball/{r}.json" for r in SWEEP}, data
    assert data["reports/ablation-metrics/ball/A4.json"]["test_pose"]["psnr"] > 0
