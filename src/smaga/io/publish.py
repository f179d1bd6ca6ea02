"""Several output folders replaced as one: a training stage's model folder and its renders lie in different
places, and no single rename swaps both.

Each new output is staged in a hidden sibling of its target. Then a journal naming the renames is written (the
commit point), the renames run (old output aside, new one in, old one deleted) and the journal is deleted. A
writer killed before the journal leaves the old outputs and staged folders that `recover` deletes; one killed
after it is rolled forward by `recover`. Every step of the roll-forward can be repeated, so a kill during
recovery is recovered by the next one, and the outputs are always all old or all new. (A kill, not a power cut:
nothing is fsynced.)

    <parent>/.<name>.pub-<pid>/    a staged output
    <parent>/.<name>.prev-<pid>/   the old output, set aside during the renames
    <key's parent>/.<key>.journal  {"moves": [[staged, target, prev], ...], "remove": [...]}, paths relative to it

`recover` must run under the targets' lock (smaga.io.lock): then every staged or set-aside folder is a dead
writer's.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator


def journal_path(key: Path) -> Path:
    return key.with_name(f".{key.name}.journal")


@dataclass(frozen=True)
class Move:
    staged: Path
    target: Path
    prev: Path


def _roll_forward(moves: list[Move], remove: list[Path]) -> None:
    """The renames of a committed publication, from wherever a killed writer stopped."""
    for m in moves:
        if m.staged.exists():  # not in place yet
            if m.target.exists():
                m.target.rename(m.prev)
            m.staged.rename(m.target)
    for path in [m.prev for m in moves] + remove:
        shutil.rmtree(path, ignore_errors=True)


def _write_journal(journal: Path, moves: list[Move], remove: list[Path]) -> None:
    # relative paths: a root copied or moved elsewhere with its journal still recovers
    rel = lambda p: os.path.relpath(p, journal.parent)  # noqa: E731
    doc = {"moves": [[rel(m.staged), rel(m.target), rel(m.prev)] for m in moves], "remove": [rel(p) for p in remove]}
    tmp = journal.with_name(f"{journal.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(doc))
    os.replace(tmp, journal)  # the commit point


def _read_journal(journal: Path) -> tuple[list[Move], list[Path]]:
    doc = json.loads(journal.read_text())
    at = lambda p: journal.parent / p  # noqa: E731
    return [Move(at(s), at(t), at(p)) for s, t, p in doc["moves"]], [at(p) for p in doc["remove"]]


def recover(key: Path, targets: list[Path]) -> None:
    """Finish a dead writer's committed publication of `targets` (journal beside `key`) and delete what an
    uncommitted one staged."""
    journal = journal_path(key)
    if journal.exists():
        _roll_forward(*_read_journal(journal))
        journal.unlink()
    stale = list(journal.parent.glob(f"{journal.name}.tmp-*"))
    for target in targets:
        for kind in ("pub", "prev"):
            stale += target.parent.glob(f".{target.name}.{kind}-*")
    for path in stale:
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()


@dataclass
class Publication:
    """New outputs staged folder by folder (`stage`), then put in place together (`commit`)."""

    key: Path  # the journal lies beside it
    remove: list[Path] = field(default_factory=list)  # deleted with the commit (a resume folder, now finished)
    moves: list[Move] = field(default_factory=list)

    def stage(self, target: Path) -> Path:
        """An empty folder that becomes `target` at the commit."""
        pid = os.getpid()
        staged = target.with_name(f".{target.name}.pub-{pid}")
        shutil.rmtree(staged, ignore_errors=True)
        staged.mkdir(parents=True)
        self.moves.append(Move(staged, target, target.with_name(f".{target.name}.prev-{pid}")))
        return staged

    def commit(self) -> None:
        journal = journal_path(self.key)
        _write_journal(journal, self.moves, self.remove)
        _roll_forward(self.moves, self.remove)
        journal.unlink()

    def discard(self) -> None:
        for m in self.moves:
            shutil.rmtree(m.staged, ignore_errors=True)


@contextlib.contextmanager
def publication(key: Path, targets: list[Path], remove: list[Path] = ()) -> Iterator[list[Path]]:
    """Yield one staged folder per target; they replace the targets together when the block succeeds, and are
    deleted when it fails (the targets untouched)."""
    pub = Publication(Path(key), [Path(p) for p in remove])
    try:
        yield [pub.stage(Path(t)) for t in targets]
    except BaseException:
        pub.discard()
        raise
    pub.commit()
