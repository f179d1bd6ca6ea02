"""A procedural test body: a cylinder torso and two tapered cylinder legs with cmu_mb joint names.

Its motion is exact rigid motion per part, so tests can measure penetration against the true surfaces:
a spin of the whole body about the vertical axis through the hips that starts smoothly and stops abruptly,
plus an optional leg swing (the legs pitch about the hip axis in opposite phase).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

REPO_CONF = Path(__file__).resolve().parents[2] / "conf" / "subject"
HIP_Z = 0.93  # Hips joint height (metres)
TORSO = dict(r=0.14, z0=0.93, z1=1.45)  # starts at the Hips joint, where the collider's torso starts
LEG = dict(x=0.085, r_top=0.075, r_bottom=0.05, z0=0.06, z1=0.95)

JOINTS = {
    "Hips": (0.0, 0.0, HIP_Z), "LHipJoint": (0.0, 0.0, HIP_Z), "LeftUpLeg": (LEG["x"], 0.0, 0.92),
    "LeftLeg": (LEG["x"], 0.0, 0.50), "LeftFoot": (LEG["x"], 0.0, 0.08), "LeftToeBase": (LEG["x"], -0.1, 0.03),
    "LowerBack": (0.0, 0.0, 1.01), "Spine": (0.0, 0.0, 1.13), "Spine1": (0.0, 0.0, 1.28),
    "Neck": (0.0, 0.0, 1.45), "Head": (0.0, 0.0, 1.55),
    "RHipJoint": (0.0, 0.0, HIP_Z), "RightUpLeg": (-LEG["x"], 0.0, 0.92), "RightLeg": (-LEG["x"], 0.0, 0.50),
    "RightFoot": (-LEG["x"], 0.0, 0.08), "RightToeBase": (-LEG["x"], -0.1, 0.03),
}
NAMES = list(JOINTS)
LEFT_LEG = {"LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"}
RIGHT_LEG = {"RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"}


def _tube(cx: float, r0: float, r1: float, z0: float, z1: float, n_ring: int, n_seg: int):
    """A capped tube: rings from z0 (radius r0) to z1 (radius r1) around x = cx; vertices, faces."""
    z = np.linspace(z0, z1, n_ring)
    r = np.linspace(r0, r1, n_ring)
    a = np.linspace(0, 2 * np.pi, n_seg, endpoint=False)
    v = np.stack([cx + r[:, None] * np.cos(a), r[:, None] * np.sin(a) + 0 * z[:, None],
                  np.broadcast_to(z[:, None], (n_ring, n_seg))], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_ring - 1), np.arange(n_seg), indexing="ij")
    p, q = i * n_seg + j, i * n_seg + (j + 1) % n_seg
    faces = np.concatenate([np.stack([p, q, p + n_seg], -1), np.stack([q, q + n_seg, p + n_seg], -1)]).reshape(-1, 3)
    caps = np.array([[cx, 0.0, z0], [cx, 0.0, z1]])
    n = len(v)
    lo = np.stack([np.full(n_seg, n), (np.arange(n_seg) + 1) % n_seg, np.arange(n_seg)], -1)
    top = (n_ring - 1) * n_seg
    hi = np.stack([np.full(n_seg, n + 1), top + np.arange(n_seg), top + (np.arange(n_seg) + 1) % n_seg], -1)
    return np.concatenate([v, caps]), np.concatenate([faces, lo, hi])


@dataclass(frozen=True)
class Body:
    """A posed procedural body: vertices [T, V, 3], faces [F, 3], joints [T, J, 3], names, fps, part [V]
    (0 torso, 1 left leg, 2 right leg), stop (first frame after the spin stops), yaw [T] and swing [T] (rad)."""

    vertices: np.ndarray
    faces: np.ndarray
    joints: np.ndarray
    names: list[str]
    fps: float
    part: np.ndarray
    stop: int
    yaw: np.ndarray
    swing: np.ndarray


def rest_mesh() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest vertices [V, 3], faces [F, 3], part labels [V]."""
    parts = [_tube(0.0, TORSO["r"], TORSO["r"], TORSO["z0"], TORSO["z1"], 28, 40),
             _tube(LEG["x"], LEG["r_bottom"], LEG["r_top"], LEG["z0"], LEG["z1"], 40, 24),
             _tube(-LEG["x"], LEG["r_bottom"], LEG["r_top"], LEG["z0"], LEG["z1"], 40, 24)]
    verts, faces, label, base = [], [], [], 0
    for k, (v, f) in enumerate(parts):
        verts.append(v)
        faces.append(f + base)
        label.append(np.full(len(v), k))
        base += len(v)
    return np.concatenate(verts), np.concatenate(faces), np.concatenate(label)


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def part_transforms(yaw: float, swing: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """World (R, t) per part (x_world = R x_rest + t): the legs pitch by +-swing about the hip axis."""
    hip = np.array([0.0, 0.0, HIP_Z])
    Rz = _rot_z(yaw)
    out = [(Rz, hip - Rz @ hip)]
    for sign in (1.0, -1.0):
        R = Rz @ _rot_x(sign * swing)
        out.append((R, hip - R @ hip))
    return out


def make_body(fps: float = 30.0, still_s: float = 0.3, ramp_s: float = 0.4, spin_s: float = 0.9,
              after_s: float = 0.8, omega: float = 2 * np.pi, swing_deg: float = 0.0) -> Body:
    """A body at rest for still_s, spinning up over ramp_s to omega (rad/s), spinning for spin_s, then
    stopping in one frame and holding still for after_s; the legs swing at 1.5 Hz while it spins."""
    v0, faces, part = rest_mesh()
    j0 = np.array([JOINTS[n] for n in NAMES])
    jpart = np.array([1 if n in LEFT_LEG else 2 if n in RIGHT_LEG else 0 for n in NAMES])
    n = int(round((still_s + ramp_s + spin_s + after_s) * fps))
    t = np.arange(n) / fps
    tm = t - still_s
    w = omega * np.clip(tm / ramp_s, 0.0, 1.0) * (t < still_s + ramp_s + spin_s)
    yaw = np.concatenate([[0.0], np.cumsum(w[1:]) / fps])
    moving = (tm > 0) & (t < still_s + ramp_s + spin_s)
    swing = np.radians(swing_deg) * np.sin(2 * np.pi * 1.5 * np.clip(tm, 0, None)) * moving
    V, J = [], []
    for k in range(n):
        tr = part_transforms(yaw[k], swing[k])
        R, tt = np.stack([r for r, _ in tr]), np.stack([x for _, x in tr])
        V.append(np.einsum("vij,vj->vi", R[part], v0) + tt[part])
        J.append(np.einsum("jab,jb->ja", R[jpart], j0) + tt[jpart])
    stop = int(np.ceil((still_s + ramp_s + spin_s) * fps))
    return Body(np.array(V, np.float32), faces, np.array(J, np.float32), NAMES, fps, part, stop, yaw, swing)


def true_depth(body: Body, garment_vertices: np.ndarray) -> np.ndarray:
    """Signed distance [T, Vg] of garment vertices to the exact procedural body (negative = inside)."""
    out = []
    for k, x in enumerate(np.asarray(garment_vertices, np.float64)):
        d = []
        for p, (R, t) in enumerate(part_transforms(body.yaw[k], body.swing[k])):
            q = (x - t) @ R  # R^T (x - t): back to the rest frame of the part
            if p == 0:
                r, z0, z1, cx = TORSO["r"] + 0 * q[:, 2], TORSO["z0"], TORSO["z1"], 0.0
            else:
                cx, z0, z1 = LEG["x"] * (1 if p == 1 else -1), LEG["z0"], LEG["z1"]
                r = np.interp(q[:, 2], [z0, z1], [LEG["r_bottom"], LEG["r_top"]])
            radial = np.hypot(q[:, 0] - cx, q[:, 1]) - r
            axial = np.maximum(z0 - q[:, 2], q[:, 2] - z1)
            d.append(np.where(axial > 0, np.hypot(np.maximum(radial, 0), axial), np.maximum(radial, axial)))
        out.append(np.min(d, axis=0))
    return np.stack(out)


@pytest.fixture(scope="package")
def spin_body() -> Body:
    return make_body()
