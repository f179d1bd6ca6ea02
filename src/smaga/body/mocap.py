"""Real motion capture on its own skeleton: DeepMimic clips (shipped in pybullet_data) and CMU-style BVH.

Both loaders return a `SkeletonClip` in smaga's skeleton convention (see `smaga.body.skeleton`): z up, metres,
every rest frame world-aligned, so a clip can be posed with `forward_kinematics` and retargeted by
`smaga.body.retargeting.retarget`. Both formats are y up; `_Y_UP_TO_Z_UP` maps (x, y, z) to (x, -z, y), a
proper rotation (det +1), applied to positions as C p and to rotations as C R C^T. The facing direction is
left as the source has it (DeepMimic faces +x, CMU faces -y after the change of axes); retargeting aligns it.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from smaga.body.rotations import axis_angle_to_matrix, quat_to_matrix
from smaga.errors import SmagaError

_Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

# pybullet's DeepMimic environment loads humanoid.urdf with globalScaling=0.25 (humanoid_stable_pd.py);
# the clips' root positions are in those scaled units, which are metres (standing root height ~0.85 m).
DEEPMIMIC_URDF_SCALE = 0.25
# The per-frame joint order of DeepMimic humanoid3d_*.txt files after duration, root position and root
# quaternion; each joint takes 4 numbers (quaternion w x y z) if spherical, 1 (angle) if revolute.
DEEPMIMIC_FRAME_JOINTS = (
    "chest", "neck", "right_hip", "right_knee", "right_ankle", "right_shoulder", "right_elbow",
    "left_hip", "left_knee", "left_ankle", "left_shoulder", "left_elbow",
)  # fmt: skip
# CMU BVH (cgspeed conversion) units: 1/0.45 inch per unit.
CMU_BVH_UNIT = 0.0254 / 0.45


@dataclass
class SkeletonClip:
    """A mocap clip on its source skeleton, z up, metres, rest pose = all local rotations identity."""

    name: str
    skeleton: str  # "deepmimic" | "cmu": selects the joint map in `retarget`
    joint_names: list[str]  # [S]
    parents: np.ndarray  # [S] int64, -1 for the root (joint 0)
    rest_joints: np.ndarray  # [S, 3] float64 rest joint positions (root at its rest position)
    local_rot: np.ndarray  # [T, S, 3, 3] float64 local rotations in world-aligned rest axes
    root_pos: np.ndarray  # [T, 3] float64 world position of the root joint
    times: np.ndarray  # [T] float64 seconds, starting at 0
    fps: float  # nominal frame rate
    source: str  # file the clip came from

    def __post_init__(self) -> None:
        S, T = len(self.joint_names), self.local_rot.shape[0]
        assert self.parents.shape == (S,), f"parents {self.parents.shape} != ({S},)"
        assert self.rest_joints.shape == (S, 3), f"rest_joints {self.rest_joints.shape} != ({S}, 3)"
        assert self.local_rot.shape == (T, S, 3, 3), f"local_rot {self.local_rot.shape} != ({T}, {S}, 3, 3)"
        assert self.root_pos.shape == (T, 3), f"root_pos {self.root_pos.shape} != ({T}, 3)"
        assert self.times.shape == (T,), f"times {self.times.shape} != ({T},)"


def _to_z_up(rot: np.ndarray | None = None, pos: np.ndarray | None = None):
    C = _Y_UP_TO_Z_UP
    return (None if rot is None else C @ rot @ C.T), (None if pos is None else pos @ C.T)


def deepmimic_dir() -> Path:
    import pybullet_data  # deferred: pybullet is only needed when a clip is read

    return Path(pybullet_data.getDataPath())


def list_deepmimic_clips() -> list[str]:
    """Names of the DeepMimic humanoid clips in pybullet_data (e.g. "walk", "spin", "dance_a"), sorted."""
    folder = deepmimic_dir() / "data" / "motions"
    return sorted(p.stem[len("humanoid3d_") :] for p in folder.glob("humanoid3d_*.txt"))


@dataclass
class _UrdfJoint:
    name: str
    parent: str  # parent link (= parent joint's name; "root" for the pelvis)
    kind: str  # spherical | revolute | fixed
    offset: np.ndarray  # [3] in the parent's frame, URDF units
    axis: np.ndarray  # [3] revolute axis


def _read_urdf(path: Path) -> list[_UrdfJoint]:
    try:
        # humanoid.urdf ends with a NUL byte, which XML parsers reject.
        root = ET.fromstring(path.read_bytes().rstrip(b"\0"))
    except (OSError, ET.ParseError) as err:
        raise SmagaError(f"{path}: unreadable URDF ({err})") from None
    joints = []
    for j in root.iter("joint"):
        origin = j.find("origin")
        rpy = np.array([float(x) for x in origin.get("rpy", "0 0 0").split()])
        if np.abs(rpy).max() > 0:
            raise SmagaError(f"{path}: joint {j.get('name')} has a rotated origin, which the loader does not model")
        axis = j.find("axis")
        joints.append(_UrdfJoint(
            name=j.get("name"), parent=j.find("parent").get("link"), kind=j.get("type"),
            offset=np.array([float(x) for x in origin.get("xyz").split()]),
            axis=np.array([float(x) for x in axis.get("xyz").split()]) if axis is not None else np.zeros(3),
        ))  # fmt: skip
    return joints


def load_deepmimic(name: str) -> SkeletonClip:
    """Read pybullet_data's `data/motions/humanoid3d_<name>.txt` on the `humanoid/humanoid.urdf` skeleton.

    Joint order: "root" (pelvis) then the URDF's joints (chest, neck, hips, knees, ankles, shoulders, elbows,
    wrists), parents before children.
    """
    path = deepmimic_dir() / "data" / "motions" / f"humanoid3d_{name}.txt"
    if not path.is_file():
        raise SmagaError(f"{path}: no DeepMimic clip {name!r}; available: {list_deepmimic_clips()}")
    try:
        doc = json.loads(path.read_text())
        frames = np.asarray(doc["Frames"], np.float64)
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise SmagaError(f"{path}: unreadable DeepMimic clip ({err})") from None
    urdf = {j.name: j for j in _read_urdf(deepmimic_dir() / "humanoid" / "humanoid.urdf") if j.name != "root"}
    names = ["root"] + list(urdf)
    index = {n: i for i, n in enumerate(names)}
    parents = np.array([-1] + [index[urdf[n].parent] for n in names[1:]], np.int64)
    assert np.all(parents[1:] < np.arange(1, len(names))), "humanoid.urdf lists a child before its parent"
    rest = np.zeros((len(names), 3))
    for i, n in enumerate(names[1:], 1):
        rest[i] = rest[parents[i]] + urdf[n].offset * DEEPMIMIC_URDF_SCALE
    width = 8 + sum(4 if urdf[n].kind == "spherical" else 1 for n in DEEPMIMIC_FRAME_JOINTS)
    if frames.ndim != 2 or frames.shape[1] != width or len(frames) < 2:
        raise SmagaError(f"{path}: frames {frames.shape}, expected [T >= 2, {width}]")

    T = len(frames)
    local = np.tile(np.eye(3), (T, len(names), 1, 1))
    local[:, 0] = quat_to_matrix(torch.from_numpy(frames[:, 4:8])).numpy()
    col = 8
    for n in DEEPMIMIC_FRAME_JOINTS:
        if urdf[n].kind == "spherical":
            local[:, index[n]] = quat_to_matrix(torch.from_numpy(frames[:, col : col + 4])).numpy()
            col += 4
        else:
            aa = frames[:, col : col + 1] * urdf[n].axis[None]
            local[:, index[n]] = axis_angle_to_matrix(torch.from_numpy(aa)).numpy()
            col += 1
    # Frame i's duration is the time to frame i + 1 (the last one is 0); some clips mix frame rates.
    durations = frames[:-1, 0]
    if np.any(durations <= 0):
        raise SmagaError(f"{path}: non-positive frame durations at frames {np.flatnonzero(durations <= 0)[:5]}")
    times = np.concatenate([[0.0], np.cumsum(durations)])
    local, _ = _to_z_up(rot=local)
    _, rest = _to_z_up(pos=rest)
    _, root_pos = _to_z_up(pos=frames[:, 1:4])
    return SkeletonClip(name, "deepmimic", names, parents, rest, local, root_pos, times,
                        float(1.0 / np.median(durations)), str(path))  # fmt: skip


def _axis_rotation(axis: str, deg: np.ndarray) -> np.ndarray:
    """[T, 3, 3] rotations about x, y or z by angles in degrees [T]."""
    aa = np.zeros((len(deg), 3))
    aa[:, "XYZ".index(axis)] = np.radians(deg)
    return axis_angle_to_matrix(torch.from_numpy(aa)).numpy()


def load_bvh(path: str | Path, unit: float = CMU_BVH_UNIT) -> SkeletonClip:
    """Read a CMU-style BVH file (joints named like anny's cmu_mb rig, y up).

    Args:
        path: the .bvh file.
        unit: metres per BVH unit (CMU's cgspeed files: 0.0564). Retargeting rescales by leg length anyway,
            so this only makes the SkeletonClip itself metric.
    """
    import bvh  # deferred: only BVH input needs it

    path = Path(path)
    try:
        doc = bvh.Bvh(path.read_text())
        nodes = doc.get_joints()
        frame_time = doc.frame_time
        frames = np.asarray(doc.frames, np.float64)
    except (OSError, UnicodeDecodeError, LookupError, StopIteration, ValueError, IndexError) as err:
        raise SmagaError(f"{path}: unreadable BVH ({type(err).__name__}: {err})") from None
    names = [n.name for n in nodes]
    if len(set(names)) != len(names):
        raise SmagaError(f"{path}: duplicate joint names")
    parents, rest, channels = [], np.zeros((len(names), 3)), []
    for i, node in enumerate(nodes):
        parents.append(-1 if i == 0 else names.index(node.parent.name))
        try:
            rest[i] = [float(x) for x in node["OFFSET"]] if i else 0.0
            ch = node["CHANNELS"]
            channels.append(ch[1 : 1 + int(ch[0])])
        except (IndexError, ValueError, TypeError) as err:
            raise SmagaError(f"{path}: joint {names[i]}: bad OFFSET/CHANNELS ({err})") from None
        if i:
            rest[i] += rest[parents[i]]
    width = sum(len(c) for c in channels)
    if frames.ndim != 2 or frames.shape[1] != width or len(frames) < 2 or not frame_time > 0:
        raise SmagaError(f"{path}: frames {frames.shape}, expected [T >= 2, {width}] with a positive Frame Time")

    T, col = len(frames), 0
    local = np.tile(np.eye(3), (T, len(names), 1, 1))
    root_pos = np.zeros((T, 3))
    for i, ch in enumerate(channels):
        for c in ch:
            if c.endswith("position") and i == 0:
                root_pos[:, "XYZ".index(c[0])] = frames[:, col]
            elif c.endswith("rotation") and c[0] in "XYZ":
                # BVH composes rotation channels in the listed order: v_parent = R_c1 R_c2 R_c3 v_local.
                local[:, i] = local[:, i] @ _axis_rotation(c[0], frames[:, col])
            else:
                raise SmagaError(f"{path}: joint {names[i]}: unsupported channel {c}")
            col += 1
    # Without position channels the root stays at its OFFSET; with them the channels give its position.
    root_pos = root_pos * unit if any(c.endswith("position") for c in channels[0]) else np.tile(rest[0], (T, 1)) * unit
    rest = rest * unit
    rest = rest - rest[0]
    local, _ = _to_z_up(rot=local)
    _, rest = _to_z_up(pos=rest)
    _, root_pos = _to_z_up(pos=root_pos)
    # a Frame Time printed with few digits (0.0333333) is a whole frame rate a hair too slow, which would drop the
    # last frame when resampled at that rate
    fps = 1.0 / frame_time
    fps = float(round(fps)) if round(fps) > 0 and abs(fps - round(fps)) <= 1e-4 * fps else float(fps)
    return SkeletonClip(path.stem, "cmu", names, np.asarray(parents, np.int64), rest, local, root_pos,
                        np.arange(T) / fps, fps, str(path))  # fmt: skip
