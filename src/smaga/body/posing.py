"""Posing a body with a motion: the arrays the garment simulator and the rasterizer consume."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from smaga.body.anny_body import BodyModel
from smaga.body.motion import Motion
from smaga.body.rotations import axis_angle_to_matrix
from smaga.body.skeleton import forward_kinematics, skin
from smaga.errors import SmagaError


@dataclass
class PosedBody:
    vertices: np.ndarray  # [T, V, 3] float32 posed body vertices (world, metres)
    joints: np.ndarray  # [T, J, 3] float32 posed joint positions
    transforms: np.ndarray  # [T, J, 4, 4] float32 G_j: rest-pose world points -> posed world points


def pose_body(body: BodyModel, motion: Motion) -> PosedBody:
    """Forward kinematics and linear blend skinning of `body` over every frame of `motion`.

    Args:
        body: rest body with V vertices and J joints.
        motion: T frames on the same rig (motion.joint_names == body.joint_names).
    Returns:
        PosedBody with vertices [T, V, 3], joints [T, J, 3], transforms [T, J, 4, 4] (float32).
    """
    if list(motion.joint_names) != list(body.joint_names):
        extra = sorted(set(motion.joint_names) ^ set(body.joint_names))
        raise SmagaError(f"motion {motion.name!r}: joints do not match rig {body.rig!r} (differ: {extra[:5]})")
    R = axis_angle_to_matrix(torch.from_numpy(motion.rotations))
    joints, G = forward_kinematics(body.parents, torch.from_numpy(body.rest_joints), R, torch.from_numpy(motion.transl))
    verts = skin(torch.from_numpy(body.rest_vertices), torch.from_numpy(body.weights), G)
    return PosedBody(verts.numpy().astype(np.float32), joints.numpy().astype(np.float32), G.numpy().astype(np.float32))
