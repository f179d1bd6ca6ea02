"""The body template file: a rest-pose mesh skinned to the subject's own skeleton, and its posing.

`template.npz` holds rest_vertices [V, 3], faces [F, 3], weights [V, J] (columns in poses.npz's joint order) and
rest_joints [J, 3] (poses.npz's, so the template poses with the very transforms every stage uses).
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from smaga.errors import SmagaError
from smaga.io.subject import Poses

ARRAYS = ("rest_vertices", "faces", "weights", "rest_joints")


@dataclass(frozen=True)
class BodyTemplate:
    rest_vertices: np.ndarray  # [V, 3] float64, rest pose, the pose file's world frame (metres)
    faces: np.ndarray  # [F, 3] int64 triangles
    weights: np.ndarray  # [V, J] float64 skinning weights, rows sum to 1
    rest_joints: np.ndarray  # [J, 3] float64: the pose file's rest joints

    def posed(self, poses: Poses, frames: list[int]) -> np.ndarray:
        """[len(frames), V, 3] vertices posed by forward kinematics and LBS at global frames `frames`."""
        from smaga.body import forward_kinematics, skin
        from smaga.body.rotations import axis_angle_to_matrix

        R = axis_angle_to_matrix(torch.from_numpy(np.asarray(poses.rotations[frames], np.float64)))
        transl = torch.from_numpy(np.asarray(poses.transl[frames], np.float64))
        _, G = forward_kinematics(poses.parents, torch.from_numpy(self.rest_joints), R, transl)
        return skin(torch.from_numpy(self.rest_vertices), torch.from_numpy(self.weights), G).numpy()


def template_file(root: Path) -> Path:
    return Path(root) / "template.npz"


def save_template(path: Path, t: BodyTemplate) -> None:
    from smaga.io.atomic import atomic_file

    with atomic_file(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **{k: getattr(t, k) for k in ARRAYS})


def read_template(path: Path, n_joints: int) -> BodyTemplate:
    """The template of `path`, checked against a skeleton of n_joints; SmagaError (one line) names the problem."""
    if not path.is_file():
        raise SmagaError(f"{path}: missing; the body template is written by `smaga template`")
    try:
        with np.load(path, allow_pickle=False) as d:
            arrays = {k: d[k] for k in ARRAYS}
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as err:
        raise SmagaError(f"{path}: not a body template ({type(err).__name__}: {err})") from None
    v, f, w, j = (arrays[k] for k in ARRAYS)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) == 0:
        raise SmagaError(f"{path}: rest_vertices shape {list(v.shape)}, need [V>0, 3]")
    if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0 or f.min() < 0 or f.max() >= len(v):
        raise SmagaError(f"{path}: faces shape {list(f.shape)} must be [F>0, 3] with indices in 0..{len(v) - 1}")
    if w.shape != (len(v), n_joints) or j.shape != (n_joints, 3):
        raise SmagaError(f"{path}: weights {list(w.shape)} / rest_joints {list(j.shape)} do not fit "
                         f"{len(v)} vertices and the {n_joints} joints of poses.npz")
    if not (np.isfinite(v).all() and np.isfinite(w).all() and np.isfinite(j).all()):
        raise SmagaError(f"{path}: non-finite vertices, weights or joints")
    if np.abs(w.sum(1) - 1.0).max() > 1e-3 or w.min() < -1e-6:
        raise SmagaError(f"{path}: weights rows must be non-negative and sum to 1")
    return BodyTemplate(v.astype(np.float64), f.astype(np.int64), w.astype(np.float64), j.astype(np.float64))
