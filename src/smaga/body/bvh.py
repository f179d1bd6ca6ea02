"""Writing a motion as a BVH file (CMU joint names, y up): what `load_bvh` reads back and Blender imports.

A `Motion` on the cmu_mb rig has world-aligned rest axes (`smaga.body.skeleton`), so each joint's BVH rotation is
its local rotation itself, carried into BVH's y-up axes (R_y = C^T R_z C, the inverse of `mocap._to_z_up`) and
written as Z X Y Euler channels (R = Rz Rx Ry, the order `load_bvh` composes them in).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import torch

from smaga.body.anny_body import BodyModel
from smaga.body.mocap import _Y_UP_TO_Z_UP, CMU_BVH_UNIT
from smaga.body.motion import Motion
from smaga.body.rotations import axis_angle_to_matrix
from smaga.body.skeleton import check_parents
from smaga.errors import SmagaError

ROTATION_CHANNELS = "Zrotation Xrotation Yrotation"


def _hierarchy(body: BodyModel, order: list[int], children: dict[int, list[int]], unit: float) -> list[str]:
    C = _Y_UP_TO_Z_UP
    rest = body.rest_joints.astype(np.float64) @ C  # rows: C^T p, y up
    parents = check_parents(body.parents)
    lines: list[str] = []

    def visit(j: int, depth: int) -> None:
        pad = "  " * depth
        offset = np.zeros(3) if parents[j] < 0 else (rest[j] - rest[parents[j]]) / unit
        head = f"ROOT {body.joint_names[j]}" if parents[j] < 0 else f"JOINT {body.joint_names[j]}"
        channels = ("6 Xposition Yposition Zposition " if parents[j] < 0 else "3 ") + ROTATION_CHANNELS
        lines.extend([pad + head, pad + "{", f"{pad}  OFFSET {offset[0]:.6f} {offset[1]:.6f} {offset[2]:.6f}",
                      f"{pad}  CHANNELS {channels}"])
        order.append(j)
        for c in children[j]:
            visit(c, depth + 1)
        if not children[j]:
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET 0.000000 1.000000 0.000000",
                          f"{pad}  }}"])
        lines.append(pad + "}")

    visit(parents.index(-1), 0)
    return lines


def write_bvh(path: str | Path, motion: Motion, body: BodyModel, unit: float = CMU_BVH_UNIT) -> None:
    """Write `motion` (on `body`'s rig, uniform) as a BVH file of `body`'s skeleton in BVH units of `unit` m."""
    from scipy.spatial.transform import Rotation

    from smaga.io.atomic import atomic_file

    if list(motion.joint_names) != list(body.joint_names):
        raise SmagaError(f"{path}: the motion's joints are not the rig's")
    if not motion.is_uniform():
        raise SmagaError(f"{path}: a BVH has one frame time; resample the motion first")
    parents = check_parents(body.parents)
    children = {j: [c for c, p in enumerate(parents) if p == j] for j in range(len(parents))}
    order: list[int] = []
    lines = ["HIERARCHY", *_hierarchy(body, order, children, unit), "MOTION", f"Frames: {motion.num_frames}",
             f"Frame Time: {1.0 / motion.fps:.8f}"]
    C = _Y_UP_TO_Z_UP
    R = axis_angle_to_matrix(torch.from_numpy(motion.rotations.astype(np.float64))).numpy()  # [T, J, 3, 3]
    R_y = C.T @ R @ C
    with warnings.catch_warnings():  # a gimbal-locked frame still gets angles that compose to its rotation
        warnings.simplefilter("ignore", UserWarning)
        euler = Rotation.from_matrix(R_y.reshape(-1, 3, 3)).as_euler("ZXY", degrees=True)
    euler = euler.reshape(motion.num_frames, len(parents), 3)
    root = (body.rest_joints[order[0]].astype(np.float64) + motion.transl.astype(np.float64)) @ C / unit
    rows = np.concatenate([root, *(euler[:, j] for j in order)], axis=1)
    with atomic_file(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n" + "\n".join(" ".join(f"{v:.6f}" for v in r) for r in rows) + "\n")
