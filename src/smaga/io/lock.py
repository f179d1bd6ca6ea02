"""One writer per output: an flock on a hidden lock file beside it. The kernel drops the lock when its holder
dies, kill -9 included, so a crashed run never leaves a stale lock behind."""

from __future__ import annotations

import contextlib
import fcntl
import os
import time
from pathlib import Path
from typing import Iterator

from smaga.errors import SmagaError


def lock_path(target: Path) -> Path:
    return target.with_name(f".{target.name}.lock")


def _holder(fd: int) -> str:
    # the holder writes its pid just after it locks: a read in between sees an empty file
    for _ in range(50):
        text = os.pread(fd, 32, 0).decode(errors="replace").strip()
        if text:
            return text
        time.sleep(0.01)
    return "unknown"


def _acquire(path: Path, target: Path, verb: str) -> int:
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = _holder(fd)
            os.close(fd)
            raise SmagaError(f"{target}: another {verb} (pid {pid}) is writing it; wait for it or stop it") from None
        # its last holder may have unlinked the file between our open and our flock: then we hold a lock on an
        # inode nobody else will open, and must lock the file now at `path` instead
        with contextlib.suppress(FileNotFoundError):
            if os.stat(path).st_ino == os.fstat(fd).st_ino:
                return fd
        os.close(fd)


@contextlib.contextmanager
def exclusive(target: str | Path, verb: str) -> Iterator[None]:
    """Hold the lock of `target` for the block; SmagaError (naming the holder's pid) when another process has it."""
    target = Path(target)
    path = lock_path(target)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = _acquire(path, target, verb)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        # unlink while still holding it: a process that opened this inode meanwhile sees it gone and retries
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
        os.close(fd)
