"""A checkpoint file whose unpickling runs code (creates a marker file): what a hostile `checkpoint.pt` would do."""

from __future__ import annotations

from pathlib import Path

import torch


def _touch(path: str) -> None:
    Path(path).touch()


class _RunsOnLoad:
    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return _touch, (self.marker,)


def write_crafted_checkpoint(path: Path, marker: Path) -> None:
    """A torch.save'd dict holding an object that creates `marker` when a full unpickler loads it."""
    torch.save({"fingerprint": "x", "payload": _RunsOnLoad(marker)}, path)


def crafted_file_runs_code(tmp: Path) -> bool:
    """Whether the crafted file really runs its code under a full unpickler (keeps the tests honest)."""
    path, marker = tmp / "probe.pt", tmp / "probe.marker"
    write_crafted_checkpoint(path, marker)
    torch.load(path, weights_only=False)
    return marker.is_file()
