"""A spinning variant of the ball fixture, shared by the nerf4d and distill tests.

The conftest ball only translates, so one camera sees it from a single direction and its depth is ambiguous.
Its latitude-stripe texture is invariant to turns about the vertical axis through the centre, so the same
images are an exact rendering of a ball that also spins: rewriting the poses to say so (root at the centre,
a global turn of 2 pi over the training frames) gives the skeleton warp a full ring of viewpoints.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from smaga.config import SmagaConfig
from smaga.experiments.warp import main as warp_main
from smaga.io.ply import read_ply
from smaga.io.subject import PreparedSubject, SubjectWriter
from smaga.stages import run_stage
from tests.helpers import make_ball_subject
from tests.helpers.templates import write_root_bound_template

RADIUS = 0.25


def make_spinning_ball(root: Path, size: int = 40, frames_per_seq: int = 8) -> Path:
    """Write <root>/data/prepared/ball (and its body template under <root>/data/template/ball); return the
    subject's folder."""
    dest = make_ball_subject(root / "data" / "prepared", size=size, frames_per_seq=frames_per_seq)
    subject = PreparedSubject(dest)
    poses = subject.poses()
    n_train = len(subject.splits()["train"].frames)
    T = poses.rotations.shape[0]
    poses.rest_joints = np.array([[0, 0, 0], [0, 0, 0.1], [0, 0, 0.2]], np.float32)
    poses.rotations = np.zeros_like(poses.rotations)
    poses.rotations[:, 0, 2] = 2 * np.pi * np.arange(T) / n_train
    SubjectWriter(dest).poses(poses)
    write_root_bound_template(root, dest)  # the ball is on no anny rig: its template is supplied, as a user's
    return dest


def ball_centre(subject_dir: Path) -> np.ndarray:
    """[3] the ball's centre at the canonical frame (the first training frame)."""
    s = PreparedSubject(subject_dir)
    return s.poses().transl[s.splits()["train"].frames[0]].astype(np.float64)


def distill_and_experiment_warp(root: Path, subject: Path, cfg: SmagaConfig, capsys, iterations: int,
                                stride: int = 3) -> dict:
    """After `smaga nerf4d` on the spinning ball: distill (its Gaussians must sit on the sphere) and
    `smaga experiment warp` (returns its JSON: {part: {row: {median_cm, p90_cm}}})."""
    run_stage("distill", cfg)
    g = read_ply(root / "data" / "canonical" / "ball" / "gaussians.ply")
    r = np.linalg.norm(g.means - ball_centre(subject), axis=1)
    assert len(g.means) >= 50 and np.median(np.abs(r - RADIUS)) < 0.05
    capsys.readouterr()
    warp_main(["--stride", str(stride), "--iterations", str(iterations), "--threads", "1", "--json",
                f"paths.root={root}", "subject.name=ball", "profile=tiny"])
    res = json.loads(capsys.readouterr().out)
    assert set(res) == {"garment", "body"} and all(set(p) == {"skeleton", "residual", "fitted"} for p in res.values())
    return res
