"""Renders and deformed node centres of every split, where `evaluate` reads them (docs/conventions.md):

    <root>/data/renders/<subject>/<method>/<split>/<cam>/<t:05d>.png
    <root>/data/renders/<subject>/<method>/<split>/centres.npy   [F, M, 3] float32, splits.json order

Each split sequence is rolled out from its first frame (a settled rest pose) over every frame up to its last,
driven only by its poses; strided splits (test_view) keep the frames they list.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from smaga.errors import SmagaError
from smaga.io.images import write_image
from smaga.io.subject import SPLITS, Camera, PreparedSubject, Sequence
from smaga.smad.data import camera_tensors, clip_of
from smaga.smad.render_nodes import render_frames
from smaga.smad.rollout import rollout_sequence
from smaga.smad.simulator import Smad


def _render_sequence(sim: Smad, subject: PreparedSubject, seq: Sequence, cams: dict[str, Camera], split_name: str,
                     cameras: list[str], dest: Path, render_cfg: Any, device: str) -> list[np.ndarray]:
    """Roll one sequence out, write its renders under dest/<split>/<cam>/; returns its listed frames' centres."""
    clip = clip_of(subject, seq, device)
    frames = rollout_sequence(sim, clip.drv)
    picked = [frames[t - clip.first] for t in clip.outputs]
    vm, K, w, h = camera_tensors(cams, cameras, clip.outputs, device)
    images = render_frames(picked, vm, K, w, h, render_cfg).clamp(0, 1).cpu().numpy()
    for k, t in enumerate(clip.outputs):
        for c, cam in enumerate(cameras):
            folder = dest / split_name / cam
            folder.mkdir(parents=True, exist_ok=True)
            write_image(folder / f"{t:05d}.png", images[k, c])
    return [g.means.cpu().numpy() for g in picked]


@torch.no_grad()
def render_splits(sim: Smad, subject: PreparedSubject, dest: Path, render_cfg: Any, device: str) -> dict[str, int]:
    """Write every split's renders and centres into the empty folder `dest` (staged by the caller, which
    publishes it). Returns frames written per split."""
    cams = subject.cameras()
    splits = subject.splits()
    counts = {}
    for name in SPLITS:
        if name not in splits:
            continue
        split = splits[name]
        missing = [c for c in split.cameras if c not in cams]
        if missing:
            raise SmagaError(f"{subject.root / 'cameras.json'}: camera '{missing[0]}' (split {name} of splits.json) "
                             "is missing")
        centres = []
        total = sum(len(seq.frames) for seq in split.sequences)
        with tqdm(total=total, desc=f"render smad: {name}", unit="frame", mininterval=5.0) as bar:
            for seq in split.sequences:
                centres += _render_sequence(sim, subject, seq, cams, name, split.cameras, dest, render_cfg, device)
                bar.update(len(seq.frames))
        (dest / name).mkdir(parents=True, exist_ok=True)
        np.save(dest / name / "centres.npy", np.stack(centres).astype(np.float32))
        counts[name] = len(centres)
    return counts
