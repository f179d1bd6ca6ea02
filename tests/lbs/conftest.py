"""A ball subject whose body template is a real triangle mesh (the shared fixture's has no faces)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull


@pytest.fixture()
def ball_root(ball_subject: Path, tmp_path: Path) -> Path:
    """paths.root of a writable copy of the ball subject with convex-hull body faces."""
    dest = tmp_path / "data" / "prepared" / "ball"
    shutil.copytree(ball_subject, dest)
    verts = np.load(dest / "gt" / "body_vertices.npy")[0]
    np.save(dest / "gt" / "body_faces.npy", ConvexHull(verts).simplices.astype(np.int64))
    return tmp_path
