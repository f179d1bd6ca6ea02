"""publish: two folders in different places replaced as one; a writer killed at any file operation of its
commit, or of a later recovery, leaves all old or all new outputs once `recover` has run."""

from __future__ import annotations

import itertools
import os
import shutil
from functools import partial
from pathlib import Path

import pytest

from smaga.io.publish import publication, recover

OPS = ("rename", "replace", "unlink", "rmdir")  # every call that changes a name or deletes one


def _layout(root: Path) -> tuple[Path, Path, Path]:
    """A model folder, a renders folder elsewhere, and a resume folder deleted by the commit."""
    return root / "models" / "m" / "ball", root / "data" / "renders" / "ball" / "m", root / "models" / "m" / ".work"


def _seed(root: Path, old: bool) -> None:
    model, renders, work = _layout(root)
    work.mkdir(parents=True)
    (work / "checkpoint.pt").write_text("state")
    if old:
        for folder in (model, renders):
            (folder / "sub").mkdir(parents=True)
            (folder / "sub" / "f.txt").write_text("old")
            (folder / "only-old.txt").write_text("old")


def _publish(root: Path) -> None:
    model, renders, work = _layout(root)
    with publication(model, [model, renders], remove=[work]) as (m, r):
        for folder in (m, r):
            (folder / "sub").mkdir()
            (folder / "sub" / "f.txt").write_text("new")


def _state(root: Path) -> str:
    """Which outputs are in place: old, new or absent when both agree (the resume folder kept or gone to
    match), else a description of the mix."""
    model, renders, work = _layout(root)
    seen = []
    for folder in (model, renders):
        if not folder.exists():
            seen.append("absent")
        else:
            seen.append((folder / "sub" / "f.txt").read_text())
            assert (folder / "only-old.txt").exists() == (seen[-1] == "old"), folder
    mixed = seen[0] != seen[1] or work.exists() == (seen[0] == "new")
    return f"mixed {seen}, work {work.exists()}" if mixed else seen[0]


def _hidden(root: Path) -> list[str]:
    model, renders, _ = _layout(root)
    return sorted(p.name for d in (model.parent, renders.parent) if d.is_dir() for p in d.iterdir()
                  if p.name.startswith(".") and p.name != ".work")


def _die_at(k: int) -> None:
    """From now on, exit at once (no handler, no cleanup: a kill -9) just before the k-th file operation."""
    count = [0]
    for name in OPS:
        real = getattr(os, name)

        def gate(*args, _real=real, **kwargs):
            count[0] += 1
            if count[0] == k:
                os._exit(9)
            return _real(*args, **kwargs)

        setattr(os, name, gate)


def _in_child(k: int, work) -> bool:
    """Run `work()` in a forked child killed at its k-th file operation; True when it finished before that."""
    pid = os.fork()
    if pid == 0:
        code = 1  # an exception in the child: neither finished nor killed
        try:
            _die_at(k)
            work()
            code = 0
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    assert code in (0, 9), code
    return code == 0


def test_a_publication_replaces_both_folders_and_deletes_the_resume_folder(tmp_path: Path):
    _seed(tmp_path, old=True)
    _publish(tmp_path)
    assert _state(tmp_path) == "new" and _hidden(tmp_path) == []


def test_a_failing_block_leaves_the_old_outputs(tmp_path: Path):
    _seed(tmp_path, old=True)
    model, renders, work = _layout(tmp_path)
    with pytest.raises(RuntimeError):
        with publication(model, [model, renders], remove=[work]) as (m, _):
            (m / "sub").mkdir()
            raise RuntimeError("render failed")
    assert _state(tmp_path) == "old" and _hidden(tmp_path) == []


def _recover(root: Path) -> None:
    model, renders, _ = _layout(root)
    recover(model, [model, renders])


@pytest.mark.parametrize("old", [True, False], ids=["replacing", "first"])
def test_a_kill_at_any_step_of_the_commit_leaves_all_old_or_all_new(tmp_path: Path, old: bool):
    before, seen = "old" if old else "absent", []
    for k in itertools.count(1):
        root = tmp_path / f"k{k}"
        _seed(root, old)
        finished = _in_child(k, partial(_publish, root))
        _recover(root)
        seen.append(_state(root))
        assert seen[-1] in (before, "new") and _hidden(root) == [], (k, seen[-1], _hidden(root))
        if finished:
            break
    assert before in seen and "new" in seen[:-1], seen  # kills fell both sides of the commit point


def test_a_kill_during_recovery_is_recovered_by_the_next_one(tmp_path: Path):
    for k in itertools.count(1):
        root = tmp_path / f"k{k}"
        _seed(root, old=True)
        if _in_child(k, partial(_publish, root)):
            break
        for j in itertools.count(1):
            trial = tmp_path / f"k{k}-j{j}"
            shutil.copytree(root, trial)
            finished = _in_child(j, partial(_recover, trial))
            _recover(trial)
            assert _state(trial) in ("old", "new") and _hidden(trial) == [], (k, j)
            if finished:
                break
