"""A workspace with the ball subject and synthetic renders of named methods (shared by evaluate and report tests).

A method is a function (subject, cam, sequence frames, index) -> [H, W, 3] render plus a centre offset: the
render is built from the subject's own ground-truth frames, so how each metric should move is known.
`write_training_log` and `write_canonical` add what the report shows of training: a DVCLive log written by
dvclive itself, and distill's pgi_metrics.json and gaussians.ply in their real formats.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Callable

import numpy as np
from scipy import ndimage

from smaga.config import SmagaConfig, compose
from smaga.io.images import write_image
from smaga.io.ply import GaussianPly, write_ply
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


def write_training_log(root: Path, stage: str, losses: tuple[str, ...], steps: int = 6) -> Path:
    """A DVCLive log of `losses` (each decaying from 1 at its own rate) at `paths.stage_report(stage, "ball")`."""
    from dvclive import Live

    log = root / "reports" / "stages" / stage / "ball" / "dvclive"
    with Live(dir=str(log), dvcyaml=False, save_dvc_exp=False) as live:
        for step in range(steps):
            for k, loss in enumerate(losses):
                live.log_metric(f"train/{loss}", math.exp(-(k + 1) * 0.5 * step))
            live.next_step()
    return log


# distill's keys with the values a run with gt/ writes, the NeRF's IoU unknown (NaN: no nerf4d metrics)
PGI_METRICS = {"n_gaussians": 96, "canonical_frame": 0, "ground_truth": True, "coverage_gaussians": 0.75,
               "coverage_template": 0.25, "precision_gaussians": 0.6, "precision_template": 1.0,
               "silhouette_iou": float("nan"), "radius": 0.03}


def ring_gaussians(n: int = 96) -> GaussianPly:
    """A ring of isotropic Gaussians around z through (0, 0, 0.5), coloured red to blue by angle, plus a green
    marker above one side, so that views around z differ."""
    angle = 2 * np.pi * np.arange(n) / n
    means = np.stack([0.2 * np.cos(angle), 0.2 * np.sin(angle), np.full(n, 0.5)], 1)
    means[: n // 8, 2] += 0.15  # the marker
    rgb = np.stack([0.5 + 0.5 * np.cos(angle), np.zeros(n), 0.5 - 0.5 * np.cos(angle)], 1)
    rgb[: n // 8] = [0.0, 0.8, 0.0]
    return GaussianPly(means=means, sh_dc=(rgb - 0.5) / 0.28209479177387814, sh_rest=np.zeros((n, 0, 3)),
                       opacity_logits=np.full(n, 3.0), log_scales=np.full((n, 3), np.log(0.02)),
                       quats=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)))


def write_canonical(root: Path, metrics: dict | None = None) -> Path:
    """`paths.canonical("ball")` as `smaga distill` leaves it: pgi_metrics.json and gaussians.ply."""
    folder = root / "data" / "canonical" / "ball"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "pgi_metrics.json").write_text(json.dumps(PGI_METRICS if metrics is None else metrics, indent=1))
    write_ply(folder / "gaussians.ply", ring_gaussians())
    return folder
