"""A takes file: one input (a video, an image folder) holding several takes, each its own sequence.

A capture often strings several takes into one file. `extract.takes` names a JSON that says where each
take lies, which split it belongs to and which of its frames no metric should score (a settling start):

    {"takes": [{"name": "walk", "split": "train", "start": 0, "end": 96, "unscored": [0, 1, 2]},
               {"name": "dance", "split": "test_pose", "start": 96, "end": 180}]}

`start` / `end` are input frame numbers ([start, end)); `unscored` are input frame numbers inside the take.
Each take becomes a sequence of its split, so every rollout starts at a take's first frame.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from smaga.errors import SmagaError
from smaga.extract.config import ExtractConfig
from smaga.extract.core import require_default_selection
from smaga.io.subject import Sequence, Split

SPLITS = ("train", "test_pose")


@dataclass(frozen=True)
class Take:
    name: str
    split: str
    start: int
    end: int
    unscored: list[int] = field(default_factory=list)


def read_takes(path: Path, n_input: int, cfg: ExtractConfig) -> list[Take]:
    """The takes of `path`, checked against an input of n_input frames; SmagaError names the file."""
    require_default_selection(cfg, "", owner=f"extract.takes={path}", hint="")
    if not path.is_file():
        raise SmagaError(f"{path}: takes file missing")
    try:
        doc = json.loads(path.read_text())
        takes = [Take(str(t["name"]), str(t["split"]), int(t["start"]), int(t["end"]),
                      [int(u) for u in t.get("unscored", [])]) for t in doc["takes"]]
    except (ValueError, KeyError, TypeError) as err:
        raise SmagaError(f"{path}: not a takes file ({type(err).__name__}: {err})") from None
    seen: set[int] = set()
    for t in takes:
        if t.split not in SPLITS or not 0 <= t.start < t.end <= n_input:
            raise SmagaError(f"{path}: take {t.name!r}: split {t.split!r} must be one of {list(SPLITS)} and "
                             f"0 <= start {t.start} < end {t.end} <= {n_input} input frames")
        if seen & set(range(t.start, t.end)) or not set(t.unscored) <= set(range(t.start, t.end)):
            raise SmagaError(f"{path}: take {t.name!r} overlaps another or lists unscored frames outside itself")
        seen |= set(range(t.start, t.end))
    if not any(t.split == "train" for t in takes):
        raise SmagaError(f"{path}: no take in the train split")
    return takes


def takes_frames(takes: list[Take], split: str) -> list[int]:
    """Input frame numbers of a split's takes, take after take."""
    return [i for t in takes if t.split == split for i in range(t.start, t.end)]


def takes_splits(takes: list[Take], input_index: list[int]) -> dict[str, Split]:
    """The splits with a sequence per take, on the global timeline (t = position in input_index)."""
    t_of = {i: t for t, i in enumerate(input_index)}
    out: dict[str, Split] = {}
    for take in takes:
        frames = [t_of[i] for i in range(take.start, take.end)]
        seq = Sequence(take.name, frames, sorted(t_of[i] for i in take.unscored))
        out.setdefault(take.split, Split(["cam00"], [])).sequences.append(seq)
    return out
