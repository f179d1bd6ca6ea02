"""The garment mesh, built on the body at rest, and how its attached vertices follow the body.

Shape. Every kind is a surface of revolution around the body's vertical axis (through the Hips joint), a
grid of `rings + 1` rings (ring 0 at the waist line, ring `rings` the hem) by `segments` columns:
- the waist ring hugs the measured cross-section of the body at the waist line (per angle, the outermost
  torso/leg vertex in a thin slab, plus `clearance`), so a non-round waist is not left gaping;
- down the garment the radius blends linearly to a round hem of radius `flare` x the mean waist radius,
  `length` metres below the waist line;
- every ring is kept at least `clearance` outside the body's cross-section at its own height (a dress hung
  from the natural waist has to clear the hips; a tight garment then hugs hips and thighs).
The waist line is the LowerBack joint's height for `skirt` and `tight` (a hip-rider), and the narrowest
torso cross-section between LowerBack and Spine for `dress` (the natural waist).

Seam. The column at angle 0 is duplicated (column `segments` repeats column 0 with u = 1), so the UV
coordinates are continuous on every triangle; `weld` maps each duplicate to its twin, which the cloth solver
simulates as one particle.

Attachment (`Bind`). A bound garment vertex follows a body vertex and the local frame spanned by that vertex
and two of its neighbours, with a constant offset in that frame: it moves with the skin (linear blend
skinning included) and turns with it. The waist ring is always bound; kind `tight` binds every vertex.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from smaga.errors import SmagaError
from smaga.synth.collision import LIMB_BONES, assign_bones, fit_capsules, joint_index, push_out
from smaga.synth.config import GarmentConfig

KINDS = ("skirt", "dress", "tight")
_SLAB = 0.02  # metres: half-thickness of the body slab a cross-section is measured on


@dataclass(frozen=True)
class Bind:
    """Attachment of garment vertices to the body.

    vertex: [B] garment vertex indices; body: [B, 3] body vertex indices (the anchor, then two neighbours
    that span its local frame); offset: [B, 3] the vertex in that local frame (metres).
    """

    vertex: np.ndarray
    body: np.ndarray
    offset: np.ndarray


@dataclass(frozen=True)
class Garment:
    """A garment mesh on the rest body.

    kind: one of KINDS; vertices: [Vg, 3] float32 rest positions (world, metres); faces: [Fg, 3] int64,
    counter-clockwise seen from outside; uv: [Vg, 2] float32 (u around from angle 0, v down from the waist);
    rings, segments: grid size (Vg = (rings + 1) * (segments + 1)); weld: [Vg] index of the simulated twin of
    each vertex (itself, except the seam column); pinned: [P] the waist ring; hem: [H] the hem ring;
    bind: how bound vertices follow the body.
    """

    kind: str
    vertices: np.ndarray
    faces: np.ndarray
    uv: np.ndarray
    rings: int
    segments: int
    weld: np.ndarray
    pinned: np.ndarray
    hem: np.ndarray
    bind: Bind


def _local_frames(body: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """body [..., V, 3], tri [B, 3] -> [..., B, 3, 3] orthonormal frames (columns: edge, in-plane, normal)."""
    o, p, q = body[..., tri[:, 0], :], body[..., tri[:, 1], :], body[..., tri[:, 2], :]
    e1 = p - o
    e1 = e1 / np.linalg.norm(e1, axis=-1, keepdims=True)
    n = np.cross(e1, q - o)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    return np.stack([e1, np.cross(n, e1), n], axis=-1)


def bind_targets(bind: Bind, body_vertices: np.ndarray) -> np.ndarray:
    """Where the bound vertices are for a posed body.

    Args:
        body_vertices: [..., V, 3]. Returns: [..., B, 3] target positions of `bind.vertex`.
    """
    assert body_vertices.shape[-1] == 3, f"body_vertices {body_vertices.shape} != [..., V, 3]"
    frames = _local_frames(body_vertices, bind.body)
    return body_vertices[..., bind.body[:, 0], :] + np.einsum("...bij,bj->...bi", frames, bind.offset)


def make_bind(vertex: np.ndarray, points: np.ndarray, rest_vertices: np.ndarray) -> Bind:
    """Bind garment vertices `vertex` (rest positions points [B, 3]) to their nearest body vertices.

    The two frame neighbours are the nearest other body vertex and, among the 12 nearest, the one that makes
    the best-conditioned triangle with the first two (largest sine of the angle), so the frame is stable.
    """
    assert points.shape == (len(vertex), 3), f"points {points.shape} != [{len(vertex)}, 3]"
    rest = np.asarray(rest_vertices, np.float64)
    tree = cKDTree(rest)
    _, anchor = tree.query(points)
    _, near = tree.query(rest[anchor], k=13)
    near = near[:, 1:]  # [B,12], the anchor itself removed
    e = rest[near] - rest[anchor][:, None]
    length = np.linalg.norm(e, axis=-1)
    if np.any(length.min(axis=1) < 1e-7):
        raise SmagaError("body mesh: duplicate vertices at a garment attachment (weld the body mesh first)")
    u = e / length[..., None]
    first = np.argmin(length, axis=1)
    u1 = u[np.arange(len(u)), first]
    sine = np.linalg.norm(np.cross(u1[:, None], u), axis=-1)
    second = np.argmax(sine, axis=1)
    tri = np.stack([anchor, near[np.arange(len(u)), first], near[np.arange(len(u)), second]], axis=1)
    frames = _local_frames(rest, tri)
    offset = np.einsum("bji,bj->bi", frames, points - rest[anchor])
    return Bind(vertex=np.asarray(vertex, np.int64), body=tri.astype(np.int64), offset=offset)


def _cross_section(points: np.ndarray, centre: np.ndarray, z: float, theta: np.ndarray) -> np.ndarray:
    """Outermost radius of `points` [N, 3] in the slab around height z, per angle theta [S] (0 where empty).

    Each angle looks at points within a window of at least +-10 degrees, so a sparse slab leaves no holes.
    """
    slab = points[np.abs(points[:, 2] - z) < _SLAB]
    if len(slab) == 0:
        return np.zeros_like(theta)
    rel = slab[:, :2] - centre[:2]
    ang = np.arctan2(rel[:, 1], rel[:, 0])
    rad = np.linalg.norm(rel, axis=1)
    half = max(np.pi / len(theta), np.radians(10.0))
    diff = np.abs((ang[None] - theta[:, None] + np.pi) % (2 * np.pi) - np.pi)  # [S,N]
    return np.where(diff < half, rad[None], 0.0).max(axis=1)


def _waist_height(kind: str, trunk: np.ndarray, joints: np.ndarray, index: dict[str, int]) -> float:
    """Height of the waist line (see the module docstring)."""
    low = joints[index["LowerBack"], 2]
    if kind != "dress":
        return float(low)
    top = joints[index["Spine"], 2]
    heights = np.linspace(low, top, 16)
    theta = np.linspace(-np.pi, np.pi, 24, endpoint=False)
    sections = [_cross_section(trunk, joints[index["Hips"]], z, theta) for z in heights]
    # A section with an empty angle is a measuring gap, not a narrow waist.
    mean_r = [r.mean() if r.min() > 0 else np.inf for r in sections]
    return float(heights[int(np.argmin(mean_r))])


def _grid_faces(rings: int, segments: int) -> np.ndarray:
    """Two triangles per quad of the (rings + 1) x (segments + 1) grid, counter-clockwise from outside."""
    i, j = np.meshgrid(np.arange(rings), np.arange(segments), indexing="ij")
    a = i * (segments + 1) + j
    b, c = a + 1, a + segments + 1  # b: next column, c: next ring down
    d = c + 1
    return np.concatenate([np.stack([a, c, d], -1).reshape(-1, 3), np.stack([a, d, b], -1).reshape(-1, 3)])


def make_garment(
    rest_vertices: np.ndarray,
    rest_joints: np.ndarray,
    joint_names,
    cfg: GarmentConfig,
    rings: int,
    segments: int,
) -> Garment:
    """Build the garment on the body at rest.

    Args:
        rest_vertices: [V, 3] body vertices at rest (metres, z up, ground z = 0).
        rest_joints: [J, 3] joint positions at rest; joint_names: J cmu_mb names.
        cfg: the garment preset; rings, segments: grid resolution (rings down, segments around).
    Returns:
        Garment with (rings + 1) * (segments + 1) vertices.
    """
    rest_vertices = np.asarray(rest_vertices, np.float64)
    rest_joints = np.asarray(rest_joints, np.float64)
    if rest_vertices.ndim != 2 or rest_vertices.shape[1] != 3:
        raise SmagaError(f"garment: rest_vertices {rest_vertices.shape} != [V, 3]")
    if rest_joints.shape != (len(joint_names), 3):
        raise SmagaError(f"garment: rest_joints {rest_joints.shape} != [{len(joint_names)}, 3] (one per name)")
    if cfg.kind not in KINDS:
        raise SmagaError(f"garment.kind: {cfg.kind!r} is not one of {KINDS}")
    if rings < 2 or segments < 8:
        raise SmagaError(f"garment: resolution rings={rings}, segments={segments} too small (need >= 2, >= 8)")
    if cfg.length <= 0 or cfg.flare <= 0 or cfg.clearance < 0 or cfg.mass_per_area <= 0:
        raise SmagaError(f"garment: length {cfg.length}, flare {cfg.flare}, mass_per_area {cfg.mass_per_area} "
                         f"must be > 0 and clearance {cfg.clearance} >= 0")
    index = joint_index(joint_names, ("Hips", "LowerBack", "Spine"))
    bones, owner = assign_bones(rest_vertices, rest_joints, joint_names)
    trunk = rest_vertices[np.isin(owner, [k for k, (a, _) in enumerate(bones) if a not in LIMB_BONES])]
    centre = rest_joints[index["Hips"]]
    z_waist = _waist_height(cfg.kind, trunk, rest_joints, index)
    if z_waist - cfg.length < 0.0:
        raise SmagaError(f"garment.length: {cfg.length} m reaches below the ground (waist line at {z_waist:.3f} m)")

    theta = np.arange(segments) * (2 * np.pi / segments)
    r_waist = _cross_section(trunk, centre, z_waist, theta)
    if np.any(r_waist <= 0):
        raise SmagaError(f"body mesh: no vertices around the waist line at z={z_waist:.3f} m")
    # Smooth the measured outline over neighbouring angles: single protruding vertices would make pleats.
    r_waist = (np.roll(r_waist, 1) + 2 * r_waist + np.roll(r_waist, -1)) / 4 + cfg.clearance
    s = np.linspace(0.0, 1.0, rings + 1)[:, None]
    radius = (1 - s) * r_waist[None] + s * (cfg.flare * r_waist.mean())
    z = z_waist - cfg.length * s[:, 0]
    for i in range(1, rings + 1):
        radius[i] = np.maximum(radius[i], _cross_section(trunk, centre, z[i], theta) + cfg.clearance)

    ang = np.concatenate([theta, [2 * np.pi]])
    radius = np.concatenate([radius, radius[:, :1]], axis=1)  # the duplicated seam column
    pts = np.stack([centre[0] + radius * np.cos(ang), centre[1] + radius * np.sin(ang),
                    np.broadcast_to(z[:, None], radius.shape)], axis=-1).reshape(-1, 3)
    # The slab measure misses capsule parts between slabs; the collider must not start in contact.
    caps = fit_capsules(rest_vertices, rest_joints, joint_names)
    pts = push_out(pts, *caps.ends(rest_joints), caps, cfg.clearance)[0]

    n_col = segments + 1
    grid = np.arange((rings + 1) * n_col).reshape(rings + 1, n_col)
    weld = grid.copy()
    weld[:, segments] = grid[:, 0]
    pts = pts.reshape(rings + 1, n_col, 3)
    pts[:, segments] = pts[:, 0]  # push_out may have moved twins apart by rounding; they are one particle
    pts = pts.reshape(-1, 3)
    uu, vv = np.meshgrid(ang / (2 * np.pi), s[:, 0], indexing="xy")
    bound = grid.reshape(-1) if cfg.kind == "tight" else grid[0]
    return Garment(
        kind=cfg.kind,
        vertices=pts.astype(np.float32),
        faces=_grid_faces(rings, segments).astype(np.int64),
        uv=np.stack([uu, vv], -1).reshape(-1, 2).astype(np.float32),
        rings=rings,
        segments=segments,
        weld=weld.reshape(-1).astype(np.int64),
        pinned=grid[0].astype(np.int64),
        hem=grid[rings].astype(np.int64),
        bind=make_bind(bound, pts[bound], rest_vertices),
    )
