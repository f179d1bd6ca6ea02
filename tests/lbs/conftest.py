"""The ball subject made into a body template: convex-hull faces and weights bound to the root joint.

The shared fixture's body has no faces, and its uniform weights make the ball follow a spine rotation it
does not perform; bound to the root (whose translation is the ball's centre) LBS can fit it exactly.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from tests.helpers.templates import write_root_bound_template


def make_ball_root(ball_subject: Path, root: Path) -> Path:
    """Copy the ball subject under `root`/data/prepared/ball with a meshed, root-bound template."""
    dest = root / "data" / "prepared" / "ball"
    shutil.copytree(ball_subject, dest)
    verts = np.load(dest / "gt" / "body_vertices.npy")[0]
    np.save(dest / "gt" / "body_faces.npy", ConvexHull(verts).simplices.astype(np.int64))
    weights = np.zeros_like(np.load(dest / "gt" / "skinning_weights.npy"))
    weights[:, 0] = 1.0
    np.save(dest / "gt" / "skinning_weights.npy", weights)
    write_root_bound_template(root, dest)
    return root


@pytest.fixture(scope="module")
def ball_root(ball_subject: Path, tmp_path_factory) -> Path:
    """paths.root of a writable copy of the ball subject (one per test module)."""
    return make_ball_root(ball_subject, tmp_path_factory.mktemp("lbs_root"))
