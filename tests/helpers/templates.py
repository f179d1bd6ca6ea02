"""Body templates for the test subjects that are not on an anny rig (the ball): written as a user would supply
one, in `smaga template`'s file format, from the fixture's own body points."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

from smaga.body.rotations import axis_angle_to_matrix
from smaga.io.subject import PreparedSubject
from smaga.template.body import BodyTemplate, save_template, template_file

import torch


def write_root_bound_template(root: Path, subject_dir: Path, frame: int = 0) -> BodyTemplate:
    """The subject's body points at `frame`, carried back to the rest pose through the root joint, meshed by
    their convex hull and bound to the root: <root>/data/template/<name>/template.npz."""
    subject = PreparedSubject(subject_dir)
    poses = subject.poses()
    posed = np.asarray(subject.gt("body_vertices")[frame], np.float64)
    R = axis_angle_to_matrix(torch.from_numpy(np.asarray(poses.rotations[frame, 0], np.float64))).numpy()
    h = np.asarray(poses.rest_joints[0], np.float64)
    rest = (posed - h - poses.transl[frame]) @ R + h  # v = R^T (v_posed - h - transl) + h
    weights = np.zeros((len(rest), len(poses.joint_names)))
    weights[:, 0] = 1.0
    template = BodyTemplate(rest, ConvexHull(rest).simplices.astype(np.int64), weights,
                            np.asarray(poses.rest_joints, np.float64))
    dest = template_file(root / "data" / "template" / subject_dir.name)
    dest.parent.mkdir(parents=True, exist_ok=True)
    save_template(dest, template)
    return template
