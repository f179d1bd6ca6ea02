"""atomic_dir: all or nothing, and what a killed writer leaves is undone by the next writer."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from smaga.io.atomic import atomic_dir, recover


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def _write(path: Path, text: str) -> None:
    with atomic_dir(path) as tmp:
        (tmp / "a.txt").write_text(text)


def test_a_failed_block_leaves_the_previous_output(tmp_path: Path):
    out = tmp_path / "out"
    _write(out, "one")
    with pytest.raises(RuntimeError):
        with atomic_dir(out) as tmp:
            (tmp / "a.txt").write_text("half")
            raise RuntimeError("stage failed")
    assert (out / "a.txt").read_text() == "one" and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_writer_killed_between_its_renames_gets_its_old_output_back(tmp_path: Path):
    out = tmp_path / "out"
    _write(out, "good")
    out.rename(tmp_path / f".out.old-{_dead_pid()}")  # what a kill -9 after the first rename leaves
    recover(out)
    assert (out / "a.txt").read_text() == "good" and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_live_writers_temporary_folder_is_left_alone(tmp_path: Path):
    live = tmp_path / f".out.tmp-{os.getppid()}"
    live.mkdir()
    stale = tmp_path / f".out.tmp-{_dead_pid()}"
    stale.mkdir()
    _write(tmp_path / "out", "x")
    assert live.is_dir() and not stale.exists()


def test_kill_9_inside_the_block_then_a_rerun_leaves_no_temp_folder(tmp_path: Path):
    out = tmp_path / "out"
    _write(out, "before")
    code = (f"import time; from smaga.io.atomic import atomic_dir\n"
            f"with atomic_dir({str(out)!r}) as tmp:\n"
            f"    (tmp / 'a.txt').write_text('partial'); print('in', flush=True); time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "in"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert any(p.name.startswith(".out.tmp-") for p in tmp_path.iterdir())  # the kill left its folder
    assert (out / "a.txt").read_text() == "before"
    _write(out, "after")
    assert (out / "a.txt").read_text() == "after" and sorted(p.name for p in tmp_path.iterdir()) == ["out"]
