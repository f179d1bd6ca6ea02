"""The garment simulator: XPBD cloth (Macklin et al. 2016) with small steps, on a capsule body collider.

Per substep (dt = 1 / (fps * substeps)), following "Small Steps in Physics Simulation" (Macklin et al. 2019),
which shows that many substeps with one solver iteration beat few substeps with many iterations:
  v <- v * (1 - damping)^(30 dt) + g dt;  x* <- x + v dt
  pinned vertices (tether_compliance = 0) are placed on their skin targets; then one Gauss-Seidel sweep over
  the distance constraints (bending, shear, then stretch, so stretch is the best satisfied), and finally the
  collision projection against the body (so frames never end inside the collider);
  v <- (x* - x) / dt.
Gauss-Seidel is vectorised by colouring: constraints of one colour share no particle, so a whole colour is
updated in a few numpy operations and the result is the same as the sequential sweep (deterministic).
Constraints on the (rings + 1) x segments particle grid (seam welded):
  stretch: ring and meridian edges (stretch_compliance), shear: both quad diagonals (shear_compliance),
  bending: distance across two edges along rings and along meridians (bend_compliance).
The body is interpolated linearly between frames for the substeps (its joints, hence capsules, and the skin
targets of the bound vertices).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from smaga.errors import SmagaError
from smaga.synth.collision import Capsules, fit_capsules, pelvis_frames, push_out, signed_distance
from smaga.synth.config import GarmentConfig
from smaga.synth.garment import Garment, bind_targets

GRAVITY = np.array([0.0, 0.0, -9.81])
_PREROLL_DAMPING = 0.3  # per 1/30 s: settles a dress in ~2 s (more damping only slows the fall into folds)
_REST_TOLERANCE = 0.02  # metres: frame 0 must put the waist where the garment was built


@dataclass(frozen=True)
class Constraints:
    """Distance constraints in coloured batches: each batch is (i [k], j [k], rest [k], compliance)."""

    batches: tuple[tuple[np.ndarray, np.ndarray, np.ndarray, float], ...]


def _grid_pairs(garment: Garment) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Particle index pairs of each constraint family (indices into the welded vertex array)."""
    R, S = garment.rings, garment.segments
    i, j = np.meshgrid(np.arange(R + 1), np.arange(S), indexing="ij")

    def g(a, b):
        return (a * (S + 1) + b % S).reshape(-1)

    up, jr = i[:-1], j[:-1]
    return {
        "ring": (g(i, j), g(i, j + 1)),
        "meridian": (g(up, jr), g(up + 1, jr)),
        "shear": (np.concatenate([g(up, jr), g(up, jr + 1)]), np.concatenate([g(up + 1, jr + 1), g(up + 1, jr)])),
        "bend": (np.concatenate([g(i, j), g(i[:-2], j[:-2])]), np.concatenate([g(i, j + 2), g(i[:-2] + 2, j[:-2])])),
    }


def _colour(a: np.ndarray, b: np.ndarray) -> list[np.ndarray]:
    """Greedy edge colouring: lists of constraint indices whose particles are all distinct within a list."""
    used: dict[int, int] = {}  # particle -> bitmask of colours already touching it
    colour = np.empty(len(a), np.int64)
    for k, (p, q) in enumerate(zip(a.tolist(), b.tolist())):
        mask = used.get(p, 0) | used.get(q, 0)
        c = (~mask & (mask + 1)).bit_length() - 1  # lowest free colour
        colour[k] = c
        used[p] = used.get(p, 0) | (1 << c)
        used[q] = used.get(q, 0) | (1 << c)
    return [np.flatnonzero(colour == c) for c in range(colour.max() + 1)] if len(a) else []


def build_constraints(garment: Garment, cfg: GarmentConfig, inv_mass: np.ndarray) -> Constraints:
    """Colour the constraint families of `garment` into batches, dropping those between two pinned particles."""
    rest = garment.vertices.astype(np.float64)
    pairs = _grid_pairs(garment)
    order = [("bend", cfg.bend_compliance), ("shear", cfg.shear_compliance),
             ("ring", cfg.stretch_compliance), ("meridian", cfg.stretch_compliance)]
    batches = []
    for name, compliance in order:
        a, b = pairs[name]
        live = (inv_mass[a] + inv_mass[b]) > 0
        a, b = a[live], b[live]
        length = np.linalg.norm(rest[a] - rest[b], axis=1)
        for idx in _colour(a, b):
            batches.append((a[idx], b[idx], length[idx], float(compliance)))
    return Constraints(batches=tuple(batches))


def vertex_masses(garment: Garment, mass_per_area: float) -> np.ndarray:
    """[Vg] lumped masses (kg): a third of each rest triangle's mass to each corner, on the welded twin."""
    v = garment.vertices.astype(np.float64)
    f = garment.weld[garment.faces]
    area = 0.5 * np.linalg.norm(np.cross(v[garment.faces[:, 1]] - v[garment.faces[:, 0]],
                                         v[garment.faces[:, 2]] - v[garment.faces[:, 0]]), axis=1)
    return np.bincount(f.reshape(-1), np.repeat(area * mass_per_area / 3.0, 3), minlength=len(v))


def _check_inputs(garment, body_vertices, body_joints, joint_names, fps, substeps, cfg):
    T = body_vertices.shape[0] if body_vertices.ndim == 3 else -1
    if body_vertices.ndim != 3 or body_vertices.shape[2] != 3 or T < 1:
        raise SmagaError(f"cloth: body_vertices {body_vertices.shape} != [T, V, 3] with T >= 1")
    if body_joints.shape != (T, len(joint_names), 3):
        raise SmagaError(f"cloth: body_joints {body_joints.shape} != [{T}, {len(joint_names)}, 3]")
    if garment.bind.body.max() >= body_vertices.shape[1]:
        raise SmagaError(f"cloth: the garment is bound to body vertex {garment.bind.body.max()} but the body "
                         f"has {body_vertices.shape[1]} vertices")
    if fps <= 0 or substeps < 1:
        raise SmagaError(f"cloth: fps {fps} must be > 0 and substeps {substeps} >= 1")
    if min(cfg.stretch_compliance, cfg.shear_compliance, cfg.bend_compliance, cfg.tether_compliance) < 0:
        raise SmagaError("garment: compliances must be >= 0")
    if not 0.0 <= cfg.damping < 1.0 or cfg.preroll < 0:
        raise SmagaError(f"garment: damping {cfg.damping} must be in [0, 1) and preroll {cfg.preroll} >= 0")
    if not 0.0 <= cfg.thickness <= cfg.clearance:
        raise SmagaError(f"garment: thickness {cfg.thickness} must be in [0, clearance = {cfg.clearance}]: the "
                         "garment is built clearance outside the body and must not start in contact")


class _Solver:
    """One garment's XPBD state stepping: particles x, v [Vg, 3] (seam twins carried along, never solved)."""

    def __init__(self, garment: Garment, cfg: GarmentConfig, caps: Capsules, dt: float):
        self.g, self.cfg, self.caps, self.dt = garment, cfg, caps, dt
        mass = vertex_masses(garment, cfg.mass_per_area)
        w = np.where(mass > 0, 1.0 / np.maximum(mass, 1e-12), 0.0)  # seam twins have no mass and are copied
        self.hard = cfg.tether_compliance == 0.0
        if self.hard:
            w[garment.bind.vertex] = 0.0
        self.w = w
        self.cons = build_constraints(garment, cfg, w)
        self.twins = np.flatnonzero(garment.weld != np.arange(len(garment.weld)))
        self.x = garment.vertices.astype(np.float64)
        self.v = np.zeros_like(self.x)

    def step(self, target: np.ndarray, a: np.ndarray, b: np.ndarray, damping: float) -> None:
        """Advance one substep; target [B, 3] skin targets of the bound vertices, a/b [C, 3] capsule ends."""
        dt, w, bound = self.dt, self.w, self.g.bind.vertex
        self.v = self.v * (1.0 - damping) ** (30.0 * dt) + GRAVITY * dt
        p = self.x + self.v * dt
        if self.hard:
            p[bound] = target
        else:
            # Soft tethers before the cloth constraints: where the skin stretches more than the cloth can
            # (a tube across two scissoring thighs), the cloth wins and slides over the skin instead of tearing.
            alpha = self.cfg.tether_compliance / dt**2
            wb = w[bound][:, None]
            p[bound] += (target - p[bound]) * (wb / (wb + alpha))
        for i, j, rest, compliance in self.cons.batches:
            d = p[j] - p[i]
            length = np.linalg.norm(d, axis=1)
            n = d / np.maximum(length, 1e-12)[:, None]
            wi, wj = w[i], w[j]
            # XPBD with one iteration per substep: lambda starts at 0, so dlambda = -C / (wi + wj + alpha/dt^2).
            dl = (length - rest) / (wi + wj + compliance / dt**2)
            p[i] += (wi * dl)[:, None] * n
            p[j] -= (wj * dl)[:, None] * n
        p, contact, normal = push_out(p, a, b, self.caps, self.cfg.thickness)
        p[self.twins] = p[self.g.weld[self.twins]]
        v = (p - self.x) / dt
        # The push-out displacement would otherwise become an outward velocity: cloth bouncing off the skin
        # every substep (restitution 1) never comes to rest on the hips. Contacts keep no outward velocity.
        vn = np.einsum("kd,kd->k", v[contact], normal)
        v[contact] -= np.maximum(vn, 0.0)[:, None] * normal
        self.v = v
        self.x = p


_SETTLED: dict[str, np.ndarray] = {}  # preroll results by their inputs' digest (see `_settled`)


def _settled(solver: "_Solver", garment: Garment, cfg: GarmentConfig, caps: Capsules, targets: np.ndarray,
             a: np.ndarray, b: np.ndarray, fps: float, substeps: int) -> np.ndarray:
    """The drape after the preroll on the frame-0 body. Every sequence of a subject starts from the same rest
    pose, so the (deterministic) preroll is run once per distinct input and its result reused, bit for bit."""
    h = hashlib.sha256(repr((cfg, fps, substeps, caps.names)).encode())
    for arr in (garment.vertices, solver.x, targets, a, b, caps.a, caps.b, caps.r_a, caps.r_b):
        h.update(np.ascontiguousarray(arr).tobytes())
    key = h.hexdigest()
    if key not in _SETTLED:
        for _ in range(int(round(cfg.preroll * fps * substeps))):
            solver.step(targets, a, b, max(cfg.damping, _PREROLL_DAMPING))
        _SETTLED[key] = solver.x.copy()
    return _SETTLED[key].copy()


def simulate(
    garment: Garment,
    body_vertices: np.ndarray,
    body_joints: np.ndarray,
    joint_names,
    fps: float,
    substeps: int,
    cfg: GarmentConfig,
) -> np.ndarray:
    """Simulate the garment on a posed body sequence whose frame 0 is the rest pose it was built on.

    Args:
        garment: from `make_garment` on the body of frame 0.
        body_vertices: [T, V, 3] posed body (metres); body_joints: [T, J, 3]; joint_names: J cmu_mb names.
        fps: frame rate; substeps: solver substeps per frame; cfg: the garment preset.
    Returns:
        [T, Vg, 3] float32 garment vertices per frame; frame 0 is the drape settled for `cfg.preroll` s.
    """
    body_vertices = np.asarray(body_vertices, np.float64)
    body_joints = np.asarray(body_joints, np.float64)
    _check_inputs(garment, body_vertices, body_joints, joint_names, fps, substeps, cfg)
    targets = bind_targets(garment.bind, body_vertices)  # [T,B,3]
    drift = np.linalg.norm(targets[0] - garment.vertices[garment.bind.vertex], axis=1).max()
    if drift > _REST_TOLERANCE:
        raise SmagaError(f"cloth: body frame 0 moves the garment's attachment by {drift:.3f} m: it is not the "
                         "rest pose the garment was built on")
    caps = fit_capsules(body_vertices[0], body_joints[0], joint_names)
    a_all, b_all = caps.ends(body_joints)
    dt = 1.0 / (fps * substeps)
    solver = _Solver(garment, cfg, caps, dt)
    solver.x = _settled(solver, garment, cfg, caps, targets[0], a_all[0], b_all[0], fps, substeps)
    solver.v[:] = 0.0  # the body is at rest in frame 0: start the sequence with a garment at rest too
    out = np.empty((len(body_vertices), len(garment.vertices), 3), np.float32)
    out[0] = solver.x
    for f in range(1, len(body_vertices)):
        for s in range(1, substeps + 1):
            u = s / substeps
            solver.step((1 - u) * targets[f - 1] + u * targets[f], (1 - u) * a_all[f - 1] + u * a_all[f],
                        (1 - u) * b_all[f - 1] + u * b_all[f], cfg.damping)
        out[f] = solver.x
    return out


def edge_stretch(garment: Garment, vertices: np.ndarray) -> np.ndarray:
    """Length / rest length of the stretch edges (rings and meridians): vertices [T, Vg, 3] -> [T, E]."""
    assert vertices.ndim == 3 and vertices.shape[1:] == garment.vertices.shape, (
        f"vertices {vertices.shape} != [T, {len(garment.vertices)}, 3]")
    pairs = _grid_pairs(garment)
    a = np.concatenate([pairs["ring"][0], pairs["meridian"][0]])
    b = np.concatenate([pairs["ring"][1], pairs["meridian"][1]])
    rest = np.linalg.norm(garment.vertices[a] - garment.vertices[b], axis=1)
    return np.linalg.norm(vertices[:, a] - vertices[:, b], axis=-1) / rest


def collider_depth(garment_vertices: np.ndarray, body_vertices: np.ndarray, body_joints: np.ndarray,
                   joint_names) -> np.ndarray:
    """Signed distance of every garment vertex to the body collider fitted on frame 0 (negative = inside).

    garment_vertices [T, Vg, 3], body_vertices [T, V, 3], body_joints [T, J, 3] -> [T, Vg] metres.
    """
    assert garment_vertices.ndim == 3 and body_joints.shape[0] == len(garment_vertices), (
        f"garment_vertices {garment_vertices.shape}, body_joints {body_joints.shape}: need [T, Vg, 3], [T, J, 3]")
    caps = fit_capsules(body_vertices[0], body_joints[0], joint_names)
    a, b = caps.ends(np.asarray(body_joints, np.float64))
    return np.stack([signed_distance(np.asarray(x, np.float64), a[t], b[t], caps)[0]
                     for t, x in enumerate(garment_vertices)])


@dataclass(frozen=True)
class SecondaryMotion:
    """How much the garment moves on its own, in the pelvis frame, over a window of frames.

    speed: mean speed (m/s) of the chosen vertices relative to the pelvis frame;
    twist_deg: largest mean rotation (degrees) of those vertices about the pelvis up axis, relative to the
    window's first frame (the lag / overshoot of a hem after the hips stop turning).
    """

    speed: float
    twist_deg: float


def secondary_motion_stat(
    garment_vertices: np.ndarray,
    body_joints: np.ndarray,
    joint_names,
    fps: float,
    vertices: np.ndarray,
    start: int = 0,
    stop: int | None = None,
) -> SecondaryMotion:
    """Secondary motion of `vertices` (e.g. `Garment.hem`) over frames [start, stop).

    A garment that follows the pelvis rigidly scores ~0; a hem that swings on after the hips stop scores high.
    Args:
        garment_vertices: [T, Vg, 3]; body_joints: [T, J, 3]; vertices: [H] garment vertex indices.
    """
    assert garment_vertices.ndim == 3 and garment_vertices.shape[2] == 3, (
        f"garment_vertices {garment_vertices.shape} != [T, Vg, 3]")
    assert body_joints.shape[0] == garment_vertices.shape[0], (
        f"body_joints {body_joints.shape} and garment_vertices {garment_vertices.shape} differ in T")
    stop = len(garment_vertices) if stop is None else stop
    if not 0 <= start < stop - 1 <= len(garment_vertices) - 1:
        raise SmagaError(f"secondary_motion_stat: window [{start}, {stop}) needs >= 2 of the "
                         f"{len(garment_vertices)} frames")
    origin, R = pelvis_frames(np.asarray(body_joints[start:stop], np.float64), joint_names)
    x = np.asarray(garment_vertices[start:stop][:, vertices], np.float64)
    local = np.einsum("tji,thj->thi", R, x - origin[:, None])  # R^T (x - o)
    speed = np.linalg.norm(np.diff(local, axis=0), axis=-1).mean() * fps
    ang = np.arctan2(local[..., 1], local[..., 0])
    dang = (ang - ang[:1] + np.pi) % (2 * np.pi) - np.pi
    return SecondaryMotion(speed=float(speed), twist_deg=float(np.degrees(np.abs(dang.mean(axis=1)).max())))
