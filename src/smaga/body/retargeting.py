"""Retargeting a `SkeletonClip` onto an anny body (cmu_mb rig).

Method (world-frame bone rotations with a rest-pose alignment; docs/body.md says why):
  1. Yaw the source so its rest pose faces -Y like the body (facing from the hip line: forward = left x up).
  2. Source forward kinematics gives each source bone's world rotation W_s(t) relative to its own rest pose
     (the source rest is all-identity, so W_s is exactly the rest-to-posed rotation).
  3. One more yaw H makes the first frame's pelvis face -Y.
  4. Each mapped target bone b gets the world rotation G_b = W_s(b)(t) A_b, where A_b is the smallest rotation
     taking the body's rest bone direction onto the source's rest bone direction (limbs only; A = I where
     the two rest poses agree: pelvis, spine, neck, feet). The posed target bone then points along the posed
     source bone whatever the two rest poses (A-pose vs arms down vs T-pose). Lumbar bones the source lacks
     get a slerp between the pelvis and chest rotations; other unmapped bones follow their parent.
  5. Local rotations L_b = G_parent^T G_b (the skeleton convention of `smaga.body.skeleton`).
  6. The root path is scaled by the leg-length ratio (hip-to-ankle height), started at x = y = 0, and lifted
     so the lowest skinned vertex over the clip touches z = 0.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from smaga.body.anny_body import BodyModel
from smaga.body.mocap import SkeletonClip, load_bvh, load_deepmimic
from smaga.body.motion import Motion
from smaga.body.rotations import matrix_slerp, matrix_to_axis_angle
from smaga.body.skeleton import check_parents, forward_kinematics, skin
from smaga.errors import SmagaError

# target bone -> (source bone, (target tip, source tip) for the rest alignment A, or None for A = I).
_DEEPMIMIC_MAP = {
    "Hips": ("root", None),
    "Spine1": ("chest", None),
    "Neck": ("neck", None),
    **{
        f"{S}{t}": (f"{s}_{src}", tips)
        for S, s in (("Left", "left"), ("Right", "right"))
        for t, src, tips in (
            ("UpLeg", "hip", (f"{S}Leg", f"{s}_knee")),
            ("Leg", "knee", (f"{S}Foot", f"{s}_ankle")),
            ("Foot", "ankle", None),
            ("Arm", "shoulder", (f"{S}ForeArm", f"{s}_elbow")),
            ("ForeArm", "elbow", (f"{S}Hand", f"{s}_wrist")),
        )
    },
}
# target bone -> (source bone a, source bone b, weight): world rotation slerp(W_a, W_b, weight). DeepMimic has
# one chest joint for the whole spine; spreading it over LowerBack/Spine/Spine1 bends the back smoothly.
_DEEPMIMIC_BLENDS = {"LowerBack": ("root", "chest", 1 / 3), "Spine": ("root", "chest", 2 / 3)}

_CMU_LIMBS = {"UpLeg": "Leg", "Leg": "Foot", "Arm": "ForeArm", "ForeArm": "Hand"}
_CMU_BONES = (
    "Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "LowerBack", "Spine", "Spine1",
    "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LThumb", "LeftFingerBase", "LeftHandFinger1", "Neck",
    "Neck1", "Head", "RightShoulder", "RightArm", "RightForeArm", "RightHand", "RThumb", "RightFingerBase",
    "RightHandFinger1", "RHipJoint", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase",
)  # fmt: skip
_CMU_MAP = {b: (b, None) for b in _CMU_BONES}
# CMU limbs align on their own child joint (same names on both sides).
_CMU_MAP.update(
    {f"{s}{p}": (f"{s}{p}", (f"{s}{c}", f"{s}{c}")) for s in ("Left", "Right") for p, c in _CMU_LIMBS.items()}
)

_MAPS = {"deepmimic": (_DEEPMIMIC_MAP, _DEEPMIMIC_BLENDS), "cmu": (_CMU_MAP, {})}
# Bones whose positions define facing and leg length, per skeleton: (left hip, right hip, left ankle, right ankle).
_LEGS = {"cmu_mb": ("LeftUpLeg", "RightUpLeg", "LeftFoot", "RightFoot")}
_REQUIRED_SOURCE = ("Hips", "LeftUpLeg", "RightUpLeg", "LeftLeg", "RightLeg", "LeftFoot", "RightFoot")


def _yaw(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _yaw_onto_minus_y(forward: np.ndarray) -> np.ndarray:
    """[3, 3] rotation about z taking the horizontal part of `forward` [3] onto -Y."""
    assert np.hypot(forward[0], forward[1]) > 1e-6, f"facing {forward} has no horizontal part"
    return _yaw(-np.pi / 2 - np.arctan2(forward[1], forward[0]))


def _align(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[3, 3] smallest rotation taking direction a [3] onto direction b [3]."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    v, c = np.cross(a, b), float(a @ b)
    if c < -1 + 1e-8:  # opposite: any half-turn about an axis orthogonal to a
        axis = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def _world_rotations(parents: np.ndarray, local: np.ndarray) -> np.ndarray:
    """[T, S, 3, 3] world rotations from local ones [T, S, 3, 3] (parents before children)."""
    world = np.empty_like(local)
    for j, p in enumerate(check_parents(parents)):
        world[:, j] = local[:, j] if p < 0 else world[:, p] @ local[:, j]
    return world


def retarget(clip: SkeletonClip, body: BodyModel) -> Motion:
    """Transfer a mocap clip onto `body`'s rig.

    Args:
        clip: from `load_deepmimic` or `load_bvh` (T frames, S source joints).
        body: the target body (rig "cmu_mb").
    Returns:
        Motion on body.joint_names: rotations [T, J, 3], transl [T, 3], the clip's times and nominal fps.
    """
    if clip.skeleton not in _MAPS:
        raise SmagaError(f"{clip.source}: no joint map for skeleton {clip.skeleton!r}; expected {sorted(_MAPS)}")
    if body.rig not in _LEGS:
        raise SmagaError(f"rig {body.rig!r}: retargeting supports {sorted(_LEGS)}")
    joint_map, blends = _MAPS[clip.skeleton]
    src = {n: i for i, n in enumerate(clip.joint_names)}
    if clip.skeleton == "cmu":
        missing = [n for n in _REQUIRED_SOURCE if n not in src]
        if missing:
            raise SmagaError(f"{clip.source}: BVH lacks joints {missing} needed to retarget (CMU naming expected)")
        if clip.joint_names[0] != "Hips":
            raise SmagaError(f"{clip.source}: BVH root joint is {clip.joint_names[0]!r}, expected 'Hips'")
        # A partial BVH maps what it has; a limb whose child joint is absent keeps A = I.
        joint_map = {b: (m[0], m[1] if m[1] and m[1][1] in src else None) for b, m in joint_map.items() if m[0] in src}
    unknown = sorted(b for b in list(joint_map) + list(blends) if b not in body.joint_names)
    if unknown:
        raise SmagaError(f"rig {body.rig!r}: unknown joints {unknown}")

    # 1. Source rest facing -> -Y. The hip line gives it: forward = (left - right) x up.
    tl_hip, tr_hip, tl_ank, tr_ank = (body.joint(n) for n in _LEGS[body.rig])
    s_l, s_r, s_la, s_ra = (src[joint_map[n][0]] for n in _LEGS[body.rig])
    rest_s = clip.rest_joints
    Rf = _yaw_onto_minus_y(np.cross(rest_s[s_l] - rest_s[s_r], [0.0, 0.0, 1.0]))
    rest_s = rest_s @ Rf.T
    local_s = Rf @ clip.local_rot @ Rf.T
    root_s = clip.root_pos @ Rf.T

    # 2-3. World rotations of the source bones, then yaw so frame 0's pelvis faces -Y.
    W = _world_rotations(clip.parents, local_s)
    H = _yaw_onto_minus_y(W[0, 0] @ np.array([0.0, -1.0, 0.0]))
    W = H @ W
    root_s = root_s @ H.T

    # 4. World rotation of every target bone, parents first.
    rest_t = body.rest_joints.astype(np.float64)
    parents_t = check_parents(body.parents)
    T, J = W.shape[0], len(body.joint_names)
    G = np.empty((T, J, 3, 3))
    for b, name in enumerate(body.joint_names):
        if name in joint_map:
            s_name, tips = joint_map[name]
            A = np.eye(3)
            if tips is not None:
                d_t = rest_t[body.joint(tips[0])] - rest_t[b]
                d_s = rest_s[src[tips[1]]] - rest_s[src[s_name]]
                A = _align(d_t, d_s)
            G[:, b] = W[:, src[s_name]] @ A
        elif name in blends:
            a, c, w = blends[name]
            G[:, b] = matrix_slerp(torch.from_numpy(W[:, src[a]]), torch.from_numpy(W[:, src[c]]), w).numpy()
        elif parents_t[b] < 0:
            raise SmagaError(f"{clip.source}: the root bone {name!r} has no source joint")
        else:
            G[:, b] = G[:, parents_t[b]]

    # 5. Local rotations.
    local_t = G.copy()
    for b in range(1, J):
        local_t[:, b] = np.swapaxes(G[:, parents_t[b]], -1, -2) @ G[:, b]

    # 6. Root path: scale by leg length (rest hip-to-ankle height), start at x = y = 0, ground the clip.
    leg_t = rest_t[[tl_hip, tr_hip], 2].mean() - rest_t[[tl_ank, tr_ank], 2].mean()
    leg_s = rest_s[[s_l, s_r], 2].mean() - rest_s[[s_la, s_ra], 2].mean()
    pelvis = root_s * (leg_t / leg_s)
    pelvis[:, :2] -= pelvis[0, :2]
    transl = pelvis - rest_t[0]
    transl[:, 2] -= _lowest_point(body, local_t, transl)
    aa = matrix_to_axis_angle(torch.from_numpy(local_t)).numpy()
    return Motion(list(body.joint_names), aa, transl, clip.fps, clip.times.copy(), clip.name)


def _lowest_point(body: BodyModel, local_rot: np.ndarray, transl: np.ndarray) -> float:
    """The lowest z of the skinned body over all frames (metres)."""
    _, G = forward_kinematics(body.parents, torch.from_numpy(body.rest_joints), torch.from_numpy(local_rot).float(),
                              torch.from_numpy(transl).float())  # fmt: skip
    verts = skin(torch.from_numpy(body.rest_vertices), torch.from_numpy(body.weights), G)
    return float(verts[..., 2].min())


def load_motion(spec: str, body: BodyModel) -> Motion:
    """A clip retargeted onto `body`: `spec` is a DeepMimic name ("spin") or a path ending in ".bvh"."""
    clip = load_bvh(spec) if Path(spec).suffix.lower() == ".bvh" else load_deepmimic(spec)
    return retarget(clip, body)
