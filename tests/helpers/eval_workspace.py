"""A workspace with the ball subject and synthetic renders of named methods (shared by evaluate and report tests).

A method is a function (subject, cam, sequence frames, index) -> [H, W, 3] render plus a centre offset: the
render is built from the subject's own ground-truth frames, so how each metric should move is known.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Callable

import numpy as np
from scipy import ndimage

from smaga.config import SmagaConfig, compose
from smaga.io.images import write_image
from smaga.io.subject import PreparedSubject

Render = Callable[[PreparedSubject, str, list[int], int], np.ndarray]


def exact(subject: PreparedSubject, cam: str, frames: list[int], i: int) -> np.ndarray:
    return subject.frame(cam, frames[i])


def lagged_blurred(subject: PreparedSubject, cam: str, frames: list[int], i: int) -> np.ndarray:
    """The previous frame of the sequence, blurred: wrong in appearance and late in motion (an LBS stand-in)."""
    return ndimage.gaussian_filter(subject.frame(cam, frames[max(i - 1, 0)]), (0.8, 0.8, 0))


def write_method(root: Path, subject: PreparedSubject, method: str, render: Render, offset: float) -> None:
    """Renders of every split and camera, and centres = all gt vertices shifted by `offset` metres in z."""
    verts = np.concatenate([subject.gt("body_vertices"), subject.gt("garment_vertices")], axis=1)
    for name, split in subject.splits().items():
        base = root / "data" / "renders" / "ball" / method / name
        for cam in split.cameras:
            (base / cam).mkdir(parents=True, exist_ok=True)
            for seq in split.sequences:
                for i, t in enumerate(seq.frames):
                    write_image(base / cam / f"{t:05d}.png", render(subject, cam, seq.frames, i))
        centres = verts[split.frames] + np.array([0.0, 0.0, offset])
        np.save(base / "centres.npy", centres.astype(np.float32))


def make_workspace(ball_subject: Path, root: Path, methods: dict[str, tuple[Render, float]]) -> Path:
    """Copy the ball subject to `<root>/data/prepared/ball` and write each method's renders; returns root."""
    shutil.copytree(ball_subject, root / "data" / "prepared" / "ball")
    subject = PreparedSubject(root / "data" / "prepared" / "ball")
    for method, (render, offset) in methods.items():
        write_method(root, subject, method, render, offset)
    return root


def config(root: Path, *overrides: str) -> SmagaConfig:
    return compose(["profile=tiny", f"paths.root={root}", "subject.name=ball", *overrides])


# every method of evaluate.methods (smad, lbs, smad_c0); C0 as late and blurred as LBS, its centres half as far off
STANDARD = {"smad": (exact, 0.0), "lbs": (lagged_blurred, 0.05), "smad_c0": (lagged_blurred, 0.025)}
