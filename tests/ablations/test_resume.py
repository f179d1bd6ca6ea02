"""A row killed with kill -9 after train-smad's first checkpoint resumes from it when the same command runs again
(what a resubmitted or requeued job does) and ends as an uninterrupted row does, byte for byte less timings."""

from __future__ import annotations

import hashlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from smaga.ablations.stage import metrics_file, resume_dir, workspace
from smaga.config import to_yaml
from tests.ablations.conftest import populate, tiny_cfg

ROW = "A4"
ITERATIONS = 24  # four checkpoints (every 6): room to kill the row between its first and its end
EXTRA = [f"ablations.row={ROW}", f"smad.train.iterations={ITERATIONS}", "smad.train.checkpoint_every=6",
         "threads=1"]
TIMING = {"seconds", "train_seconds", "total_seconds", "render_seconds", "peak_rss_mb"}


def _command(root: Path) -> list[str]:
    """The row's command line from a params file of its own (what `dvc repro` and a SLURM job run)."""
    params = root.parent / f"{root.name}.params.yaml"
    params.write_text(to_yaml(tiny_cfg(root, *EXTRA)))
    return [sys.executable, "-m", "smaga.cli", "ablate", "--params", str(params)]


def _run(root: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
    return subprocess.run(_command(root), cwd=root.parent, env=env, capture_output=True, text=True, timeout=900)


def _killed_after_first_checkpoint(root: Path) -> bool:
    work = resume_dir(tiny_cfg(root, *EXTRA), ROW)
    proc = subprocess.Popen(_command(root), cwd=root.parent, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 600
    while proc.poll() is None and time.monotonic() < deadline:
        if any(work.glob(f"models/ablate_{ROW}/.ball.work-*/state/checkpoint.pt")):
            proc.send_signal(signal.SIGKILL)
            break
        time.sleep(0.005)
    return proc.wait() == -signal.SIGKILL


def _without_timings(path: Path) -> object:
    """A file's sha256, or for JSON its content less the timing fields, for a DVCLive .tsv its rows less the
    wall-clock column."""
    if path.suffix == ".json":
        doc = json.loads(path.read_text())
        return {k: v for k, v in doc.items() if k not in TIMING} if isinstance(doc, dict) else doc
    if path.suffix == ".tsv":
        rows = [line.split("\t") for line in path.read_text().splitlines()]
        keep = [i for i, name in enumerate(rows[0]) if name != "timestamp"]
        return [[r[i] for i in keep] for r in rows]
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _contents(root: Path) -> dict[str, object]:
    ws = workspace(tiny_cfg(root, *EXTRA), ROW)
    files = sorted(p for p in ws.rglob("*") if p.is_file())
    got = {str(p.relative_to(ws)): _without_timings(p) for p in files}
    got["metrics"] = json.loads(metrics_file(tiny_cfg(root, *EXTRA), ROW).read_text())
    return got


def test_a_killed_row_resumes_and_ends_as_an_uninterrupted_one(tmp_path, ball_subject):
    whole, killed = populate(tmp_path / "whole", ball_subject), populate(tmp_path / "killed", ball_subject)
    assert _run(whole).returncode == 0
    assert _killed_after_first_checkpoint(killed), "the row ended before its kill"
    cfg = tiny_cfg(killed, *EXTRA)
    assert not workspace(cfg, ROW).exists() and resume_dir(cfg, ROW).is_dir()  # nothing published, state kept
    again = _run(killed)
    assert again.returncode == 0, again.stderr[-3000:]
    assert f"row {ROW} resumes from" in again.stderr
    # tqdm's first count of the rerun: training continues from the checkpoint, not from 0
    first = re.search(rf"train-smad:\s+\d+%\|[^|]*\|\s*(\d+)/{ITERATIONS}", again.stderr)
    assert first and int(first.group(1)) >= 6, again.stderr[-2000:]
    assert _contents(killed) == _contents(whole)
    assert not resume_dir(cfg, ROW).exists()
