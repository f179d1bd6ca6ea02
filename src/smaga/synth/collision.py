"""The body as the cloth sees it: tapered capsules along the bones, fitted to the body mesh at rest.

Why capsules and not the mesh: a nearest-point query on the 13.7k-vertex anny mesh per cloth substep would
need a new KD-tree every substep (the body moves) and gives noisy normals in the crotch and armpits, where a
skirt is pushed back and forth between two surfaces. A capsule is a smooth, exact signed distance that moves
with two joints, costs a few vector operations per cloth vertex, and can be interpolated between frames by
interpolating its two end joints. Its error (a tapered capsule is only an approximation of a thigh) is
absorbed by the collision margin `GarmentConfig.thickness`.

Each capsule runs between two named joints with a radius that varies linearly from one end to the other; the
radii are a least-squares fit of the distances of the body vertices assigned to that bone (nearest axis),
shifted outward to their 75th percentile, so that the collider sits slightly outside the mean surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smaga.errors import SmagaError

# (a, b, required): bones of the cmu_mb rig that a skirt can touch. There is no capsule across the pelvis:
# its end spheres (radius ~ the hip depth) bulge far outside the hips at the sides; the torso covers them.
# Optional bones (feet, arms, head) are used when the rig has them; they also matter because their vertices
# would otherwise be assigned to the torso or thigh bones and inflate those radii.
BONES: tuple[tuple[str, str, bool], ...] = (
    ("Hips", "Spine", True),
    ("Spine", "Neck", False),
    ("LeftUpLeg", "LeftLeg", True),
    ("LeftLeg", "LeftFoot", True),
    ("RightUpLeg", "RightLeg", True),
    ("RightLeg", "RightFoot", True),
    ("LeftFoot", "LeftToeBase", False),
    ("RightFoot", "RightToeBase", False),
    ("LeftArm", "LeftForeArm", False),
    ("LeftForeArm", "LeftHand", False),
    ("RightArm", "RightForeArm", False),
    ("RightForeArm", "RightHand", False),
    ("Neck", "Head", False),
)
# Bones whose vertices do not belong to the lower torso and legs (the part a skirt is measured on).
LIMB_BONES = frozenset({"LeftArm", "LeftForeArm", "RightArm", "RightForeArm", "Neck"})
_MIN_RADIUS = 0.01  # metres; a degenerate fit must not make a bone vanish


@dataclass(frozen=True)
class Capsules:
    """A body collider: C tapered capsules between joints.

    a, b: [C] joint indices of the two ends; r_a, r_b: [C] radii at those ends (metres);
    names: the C (joint a, joint b) pairs.
    """

    a: np.ndarray
    b: np.ndarray
    r_a: np.ndarray
    r_b: np.ndarray
    names: tuple[tuple[str, str], ...]

    def ends(self, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """joints [..., J, 3] -> capsule end points ([..., C, 3], [..., C, 3])."""
        return joints[..., self.a, :], joints[..., self.b, :]


def joint_index(joint_names: list[str] | tuple[str, ...], required: tuple[str, ...]) -> dict[str, int]:
    """Name -> index of every joint, raising SmagaError naming the required joints that are missing."""
    index = {n: i for i, n in enumerate(joint_names)}
    missing = [n for n in required if n not in index]
    if missing:
        raise SmagaError(f"body joints: missing {missing} (have {list(joint_names)})")
    return index


def _segment_closest(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """p [N,3], a/b [C,3] -> (t [N,C] in [0,1], offset p - closest [3,N,C]).

    Written per coordinate on [N, C] arrays: numpy's [N, C, 3] reductions are several times slower, and this
    runs every cloth substep.
    """
    ab = b - a  # [C,3]
    inv = 1.0 / np.maximum(np.einsum("cd,cd->c", ab, ab), 1e-12)
    ap = [p[:, k, None] - a[None, :, k] for k in range(3)]  # 3 x [N,C]
    t = np.clip((ap[0] * ab[:, 0] + ap[1] * ab[:, 1] + ap[2] * ab[:, 2]) * inv, 0.0, 1.0)
    return t, np.stack([ap[k] - t * ab[:, k] for k in range(3)])


def assign_bones(vertices: np.ndarray, joints: np.ndarray, joint_names) -> tuple[list[tuple[str, str]], np.ndarray]:
    """Assign each body vertex to its nearest bone axis.

    Args:
        vertices: [V, 3] body vertices; joints: [J, 3] joint positions (same pose).
    Returns:
        bones: the (a, b) joint-name pairs present in this rig; owner: [V] index into `bones`.
    """
    assert vertices.ndim == 2 and vertices.shape[1] == 3, f"vertices {vertices.shape} != [V, 3]"
    assert joints.ndim == 2 and joints.shape[1] == 3, f"joints {joints.shape} != [J, 3]"
    index = joint_index(joint_names, tuple(n for a, b, req in BONES if req for n in (a, b)))
    bones = [(a, b) for a, b, _ in BONES if a in index and b in index]
    ia = np.array([index[a] for a, _ in bones])
    ib = np.array([index[b] for _, b in bones])
    _, off = _segment_closest(vertices.astype(np.float64), joints[ia], joints[ib])
    return bones, np.argmin(np.sum(off**2, axis=0), axis=1)


def fit_capsules(vertices: np.ndarray, joints: np.ndarray, joint_names) -> Capsules:
    """Fit tapered capsules to the body at rest.

    Args:
        vertices: [V, 3] rest body vertices (metres); joints: [J, 3] rest joints; joint_names: J names.
    Returns:
        Capsules whose radii are fitted per bone (see the module docstring).
    """
    vertices = np.asarray(vertices, np.float64)
    joints = np.asarray(joints, np.float64)
    bones, owner = assign_bones(vertices, joints, joint_names)
    index = {n: i for i, n in enumerate(joint_names)}
    required = {(a, b) for a, b, req in BONES if req}
    keep, r_a, r_b = [], [], []
    for c, (a, b) in enumerate(bones):
        pa, pb = joints[index[a]], joints[index[b]]
        t, off = _segment_closest(vertices[owner == c], pa[None], pb[None])
        t, d = t[:, 0], np.linalg.norm(off[:, :, 0], axis=0)
        # Vertices beyond the ends (a foot sole, the top of the head) say nothing about the radius along the bone.
        inner = (t > 0.02) & (t < 0.98)
        if inner.sum() < 8:
            if (a, b) in required:
                raise SmagaError(f"body mesh: too few vertices around bone {a}-{b} ({int(inner.sum())}) to fit it")
            continue
        t, d = t[inner], d[inner]
        design = np.stack([1.0 - t, t], axis=1)
        (ra, rb), *_ = np.linalg.lstsq(design, d, rcond=None)
        shift = np.percentile(d - design @ np.array([ra, rb]), 75.0)
        keep.append((index[a], index[b], (a, b)))
        r_a.append(max(ra + shift, _MIN_RADIUS))
        r_b.append(max(rb + shift, _MIN_RADIUS))
    return Capsules(
        a=np.array([k[0] for k in keep]),
        b=np.array([k[1] for k in keep]),
        r_a=np.array(r_a),
        r_b=np.array(r_b),
        names=tuple(k[2] for k in keep),
    )


def signed_distance(
    points: np.ndarray, a: np.ndarray, b: np.ndarray, caps: Capsules
) -> tuple[np.ndarray, np.ndarray]:
    """Distance of points to the capsule union (negative inside) and the outward direction of the nearest one.

    Args:
        points: [N, 3]; a, b: [C, 3] capsule end points at this instant (from `Capsules.ends`).
    Returns:
        d: [N] signed distance (metres); n: [N, 3] unit outward normal of the deepest capsule.
    """
    assert points.ndim == 2 and points.shape[1] == 3, f"points {points.shape} != [N, 3]"
    assert a.shape == b.shape == (len(caps.a), 3), f"capsule ends {a.shape}, {b.shape} != [{len(caps.a)}, 3]"
    t, off = _segment_closest(points, a, b)
    dist = np.sqrt(off[0] ** 2 + off[1] ** 2 + off[2] ** 2)  # [N,C]
    sd = dist - (caps.r_a + t * (caps.r_b - caps.r_a))
    k = np.argmin(sd, axis=1)
    rows = np.arange(len(points))
    n = off[:, rows, k].T / np.maximum(dist[rows, k], 1e-9)[:, None]
    return sd[rows, k], n


def push_out(
    points: np.ndarray, a: np.ndarray, b: np.ndarray, caps: Capsules, margin: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Move points closer than `margin` to the capsules out to `margin`, along the deepest capsule's normal.

    Two passes, because a point pushed out of one thigh in the crotch can land inside the other one.
    Args:
        points: [N, 3]; a, b: [C, 3] capsule ends.
    Returns:
        moved: new [N, 3] points; contact: [K] indices of the points that were moved; normal: [K, 3] the
        outward normal of their last push.
    """
    p = points.copy()
    normal = np.zeros_like(p)
    touched = np.zeros(len(p), bool)
    for _ in range(2):
        d, n = signed_distance(p, a, b, caps)
        inside = d < margin
        if not inside.any():
            break
        p[inside] += (margin - d[inside])[:, None] * n[inside]
        normal[inside] = n[inside]
        touched |= inside
    contact = np.flatnonzero(touched)
    return p, contact, normal[contact]


def pelvis_frames(joints: np.ndarray, joint_names) -> tuple[np.ndarray, np.ndarray]:
    """The pelvis frame per frame: origin at Hips, x to the body's left hip, z up the spine.

    Args:
        joints: [T, J, 3]. Returns: origin [T, 3], R [T, 3, 3] whose columns are the frame axes in world
        (the identity for an upright body facing -Y).
    """
    assert joints.ndim == 3 and joints.shape[2] == 3, f"joints {joints.shape} != [T, J, 3]"
    ix = joint_index(joint_names, ("Hips", "Spine", "LeftUpLeg", "RightUpLeg"))
    x = joints[:, ix["LeftUpLeg"]] - joints[:, ix["RightUpLeg"]]
    x = x / np.linalg.norm(x, axis=-1, keepdims=True)
    up = joints[:, ix["Spine"]] - joints[:, ix["Hips"]]
    z = up - np.sum(up * x, -1, keepdims=True) * x
    z = z / np.linalg.norm(z, axis=-1, keepdims=True)
    y = np.cross(z, x)
    return joints[:, ix["Hips"]].copy(), np.stack([x, y, z], axis=-1)
