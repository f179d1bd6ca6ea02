"""A training stage's outputs: one writer at a time, a resume state kept apart from the outputs, and every
output (model folder, renders) published in one step once all of it is computed (docs/conventions.md).

Beside the model folder `<parent>/<name>` (none of them a DVC output, so `dvc repro` never deletes them):

    .<name>.lock                 held while a run writes (smaga.io.lock)
    .<name>.work-<fingerprint>/  the resume state of the run keyed by that fingerprint; deleted by its publication
        state/                   the last checkpoint and a copy of the training log as of it, replaced as a unit
        <log>/                   the training log being written
    .<name>.journal              only while publishing (smaga.io.publish)
"""

from __future__ import annotations

import contextlib
import json
import shutil
import sys
from pathlib import Path
from typing import Any, Callable, Iterator

from smaga.io.atomic import atomic_dir, atomic_file
from smaga.io.lock import exclusive
from smaga.io.publish import publication, recover

STATE = "state"
CHECKPOINT = "checkpoint.pt"
SUMMARY = "summary.json"  # a stage's metrics in its stage report (PathsConfig.stage_report), declared in dvc.yaml
LOG = "dvclive"  # a training stage's DVCLive folder: in the resume folder while training, in its stage report after


def write_summary(report: Path, doc: dict[str, Any]) -> Path:
    """Write a stage's metrics as `report`/summary.json (atomic: a reader never sees half a file)."""
    path = Path(report) / SUMMARY
    with atomic_file(path) as tmp:
        tmp.write_text(json.dumps(doc, indent=1) + "\n")
    return path


def work_dir(model_dir: Path, fingerprint: str) -> Path:
    return model_dir.with_name(f".{model_dir.name}.work-{fingerprint}")


class StageOutputs:
    """The outputs of one run of a training stage, held under their lock (see `stage_outputs`)."""

    def __init__(self, model_dir: Path, others: list[Path]) -> None:
        self.model_dir, self.others = model_dir, others
        self._work: list[Path] = []

    def work(self, fingerprint: str) -> Path:
        """The resume folder of the run `fingerprint` (created). Other runs' are deleted: only the latest
        configuration resumes, and a changed one must not leave its checkpoint behind for ever."""
        work = work_dir(self.model_dir, fingerprint)
        for old in self.model_dir.parent.glob(f".{self.model_dir.name}.work-*"):
            if old != work:
                shutil.rmtree(old)
        work.mkdir(parents=True, exist_ok=True)
        self._work = [work]
        return work

    def publish(self) -> contextlib.AbstractContextManager[list[Path]]:
        """Staged folders for the model folder and the others, in that order: they replace them all when the
        block succeeds, and the resume folder goes with that commit."""
        return publication(self.model_dir, [self.model_dir, *self.others], remove=self._work)


@contextlib.contextmanager
def stage_outputs(verb: str, model_dir: Path, *others: Path) -> Iterator[StageOutputs]:
    """Lock `model_dir` (SmagaError when another `verb` holds it), finish or undo what a killed run left, and
    yield the outputs."""
    model_dir = Path(model_dir)
    with exclusive(model_dir, verb):
        recover(model_dir, [model_dir, *others])
        yield StageOutputs(model_dir, [Path(p) for p in others])


def save_state(work: Path, write_checkpoint: Callable[[Path], None], log: Path | None) -> None:
    """Replace the resume state: the checkpoint written by `write_checkpoint(path)` and a copy of the log, as a
    unit, so a resumed run continues the very log that matches its checkpoint."""
    with atomic_dir(work / STATE) as tmp:
        write_checkpoint(tmp / CHECKPOINT)
        if log is not None and log.is_dir():
            shutil.copytree(log, tmp / log.name)


def restore_log(work: Path, log: Path) -> None:
    """Put the log back as it was at the saved checkpoint: rows a killed run logged after it would repeat."""
    shutil.rmtree(log, ignore_errors=True)
    saved = work / STATE / log.name
    if saved.is_dir():
        shutil.copytree(saved, log)


def _canonical(obj: Any) -> Any:
    """`obj` with equal strings made one object and its containers rebuilt, none shared."""
    if isinstance(obj, str):
        return sys.intern(obj)
    if type(obj) in (list, tuple):
        return type(obj)(_canonical(v) for v in obj)
    if isinstance(obj, dict):  # dict or OrderedDict (a state_dict, whose _metadata load_state_dict reads)
        out = type(obj)((_canonical(k), _canonical(v)) for k, v in obj.items())
        if hasattr(obj, "_metadata"):
            out._metadata = _canonical(obj._metadata)
        return out
    return obj


def save_torch(path: Path, doc: Any) -> None:
    """torch.save `doc` to `path` (atomically), its bytes a function of its values alone, so that a resumed run
    writes the very file an uninterrupted one does. Pickle writes an object it has seen before as a reference,
    and which strings are one object differs (an uninterrupted run's come from the code, a resumed run's from its
    checkpoint): `_canonical` fixes that. Through a file object, torch names the zip's inner folder "archive",
    not after the file (whose temporary name holds the PID)."""
    import torch

    with atomic_file(path) as tmp, open(tmp, "wb") as f:
        torch.save(_canonical(doc), f)
