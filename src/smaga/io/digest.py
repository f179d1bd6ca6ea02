"""Content digests of a training stage's inputs, for its resume check.

A train stage keeps an interrupted run's checkpoint in a resume folder beside its outputs, named by this key
(smaga.io.outputs), so a rerun, `dvc repro` included, picks up where it stopped. A checkpoint may be resumed only
when it was trained on the very same inputs: keying it on settings and the subject's name alone would let a
stale checkpoint survive a change of the frames.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

# Ground truth is for scoring only; a training stage never reads it, so it does not key a checkpoint either.
SKIPPED = ("gt",)


def _files(path: Path) -> list[Path]:
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise FileNotFoundError(f"{path}: no such input to digest")
    return sorted(p for p in path.rglob("*") if p.is_file() and p.relative_to(path).parts[0] not in SKIPPED)


def content_digest(*paths: Path) -> str:
    """sha256 (16 hex digits) over the relative names and bytes of every file of `paths` (files or folders,
    recursively, `gt/` left out), in a fixed order."""
    h = hashlib.sha256()
    for root in map(Path, paths):
        for f in _files(root):
            name = f.relative_to(root).as_posix() if root.is_dir() else f.name
            h.update(name.encode() + b"\0")
            h.update(hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()[:16]
