"""lock: a second writer of the same output is refused with the first one's pid, and a holder killed with
kill -9 leaves no stale lock."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from smaga.errors import SmagaError
from smaga.io.lock import exclusive, lock_path


def test_a_second_holder_is_refused_with_one_line_naming_the_target_and_the_pid(tmp_path: Path):
    target = tmp_path / "models" / "smad" / "ball"
    with exclusive(target, "train-smad"):
        assert lock_path(target).read_text().strip() == str(os.getpid())
        with pytest.raises(SmagaError) as err:
            with exclusive(target, "train-smad"):
                pass
    msg = str(err.value)
    assert "\n" not in msg and str(target) in msg and f"pid {os.getpid()}" in msg and "train-smad" in msg
    assert not lock_path(target).exists()  # released and removed
    with exclusive(target, "train-smad"):  # free again
        pass


def test_a_holder_killed_with_sigkill_leaves_no_stale_lock(tmp_path: Path):
    target = tmp_path / "ball"
    code = (f"import time; from smaga.io.lock import exclusive\n"
            f"with exclusive({str(target)!r}, 'nerf4d'):\n"
            f"    print('in', flush=True); time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "in"
        with pytest.raises(SmagaError, match=rf"pid {proc.pid}\b"):
            with exclusive(target, "nerf4d"):
                pass
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert lock_path(target).exists()  # the killed holder could not remove its file ...
    with exclusive(target, "nerf4d"):  # ... but the kernel dropped its lock
        pass
    assert not lock_path(target).exists()


def test_other_targets_do_not_share_a_lock(tmp_path: Path):
    with exclusive(tmp_path / "smad" / "ball", "train-smad"), exclusive(tmp_path / "smad_c0" / "ball", "train-smad"):
        pass
