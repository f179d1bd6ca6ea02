"""Run the extract stage in-process on a composed config rooted in a temp folder."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smaga.config import compose
from smaga.extract.stage import run
from smaga.io.subject import Camera, PreparedSubject


def extract(tmp: Path, name: str, *overrides: str) -> PreparedSubject:
    # the fixtures are ours: every extraction here opts in to their pickles (test_bad_input checks the refusal)
    cfg = compose(["subject=custom", f"subject.name={name}", f"paths.root={tmp / 'out'}",
                   "extract.allow_pickle=true", *overrides])
    run(cfg)
    return PreparedSubject(cfg.paths.prepared(name))


def project(cam: Camera, X: np.ndarray) -> np.ndarray:
    """[N, 3] world points -> [N, 2] pixels."""
    x = X @ cam.w2c[:3, :3].T + cam.w2c[:3, 3]
    uv = x @ cam.K.T
    return uv[:, :2] / uv[:, 2:]


def reprojection_error(true: Camera, got: Camera, n: int = 50) -> float:
    """Max pixel distance between the two cameras' projections of random points around the subject."""
    X = np.random.default_rng(1).uniform([-0.5, -0.5, 0.2], [0.5, 0.5, 1.8], (n, 3))
    return float(np.abs(project(true, X) - project(got, X)).max())


def iou(a: np.ndarray, b: np.ndarray) -> float:
    a, b = a > 0.5, b > 0.5
    return float((a & b).sum() / max((a | b).sum(), 1))
