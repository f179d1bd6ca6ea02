"""A motion on a target rig, and the time operations the synthetic benchmark applies to it.

A `Motion` is what `pose_body` consumes: local axis-angle rotations in the skeleton convention of
`smaga.body.skeleton` (world-aligned rest axes, joint 0 = global orientation) plus the root translation
(posed root = rest root + transl), sampled at times `times` (seconds, increasing, starting at 0). Clips read
from DeepMimic files have per-frame durations, so `times` need not be uniform until `resample`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import torch

from smaga.body.rotations import axis_angle_to_quat, quat_slerp, quat_to_axis_angle
from smaga.errors import SmagaError


@dataclass
class Motion:
    joint_names: list[str]  # [J] names of the target rig's joints, in its order
    rotations: np.ndarray  # [T, J, 3] float32 local axis-angle (joint 0 = global orientation)
    transl: np.ndarray  # [T, 3] float32 root translation (metres, world)
    fps: float  # nominal frame rate (exact once `resample`d)
    times: np.ndarray | None = None  # [T] float64 seconds from the first frame; None = uniform at fps
    name: str = ""

    def __post_init__(self) -> None:
        J, T = len(self.joint_names), self.rotations.shape[0]
        assert self.rotations.shape == (T, J, 3), f"rotations {self.rotations.shape} != ({T}, {J}, 3)"
        assert self.transl.shape == (T, 3), f"transl {self.transl.shape} != ({T}, 3)"
        assert self.fps > 0, f"fps {self.fps} must be positive"
        self.rotations = np.asarray(self.rotations, np.float32)
        self.transl = np.asarray(self.transl, np.float32)
        if self.times is None:
            self.times = np.arange(T, dtype=np.float64) / self.fps
        self.times = np.asarray(self.times, np.float64)
        assert self.times.shape == (T,), f"times {self.times.shape} != ({T},)"
        assert T == 0 or self.times[0] == 0.0, f"times must start at 0, got {self.times[:1]}"
        assert np.all(np.diff(self.times) > 0), "times must be strictly increasing"

    @property
    def num_frames(self) -> int:
        return self.rotations.shape[0]

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame."""
        return float(self.times[-1]) if self.num_frames else 0.0

    def is_uniform(self) -> bool:
        return bool(np.allclose(self.times, np.arange(self.num_frames) / self.fps, rtol=0, atol=1e-6))

    def cut(self, max_frames: int) -> "Motion":
        """The first `max_frames` frames."""
        return replace(self, rotations=self.rotations[:max_frames], transl=self.transl[:max_frames],
                       times=self.times[:max_frames])  # fmt: skip


def _interpolate(motion: Motion, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotations [N, J, 3] (slerp) and translations [N, 3] (linear) of `motion` at times t [N]."""
    times = motion.times
    i1 = np.clip(np.searchsorted(times, t, side="right"), 1, len(times) - 1)
    i0 = i1 - 1
    a = np.clip((t - times[i0]) / (times[i1] - times[i0]), 0.0, 1.0)
    q = axis_angle_to_quat(torch.from_numpy(motion.rotations.astype(np.float64)))
    w = torch.from_numpy(a)[:, None].expand(-1, q.shape[1])
    rot = quat_to_axis_angle(quat_slerp(q[i0], q[i1], w)).numpy()
    tr = (1 - a)[:, None] * motion.transl[i0] + a[:, None] * motion.transl[i1]
    return rot, tr


def resample(motion: Motion, fps: float) -> Motion:
    """Uniform samples at `fps` over the clip's duration (slerp on rotations, linear on translation).

    Uses the clip's `times`, so non-uniform source durations (DeepMimic) are honoured. At the clip's own uniform
    rate this returns the same frames.
    """
    assert fps > 0, f"fps {fps} must be positive"
    if motion.num_frames < 2:
        raise SmagaError(f"motion {motion.name!r}: {motion.num_frames} frame(s), need >= 2 to resample")
    if motion.is_uniform() and abs(fps - motion.fps) < 1e-9:
        return replace(motion, times=None, fps=float(fps), rotations=motion.rotations.copy(),
                       transl=motion.transl.copy())  # fmt: skip
    # The 1e-9 guard keeps the last frame when the duration is an exact multiple of the period.
    n = int(np.floor(motion.duration * fps + 1e-9)) + 1
    rot, tr = _interpolate(motion, np.arange(n, dtype=np.float64) / fps)
    return Motion(motion.joint_names, rot, tr, float(fps), None, motion.name)


def time_scale(motion: Motion, s: float) -> Motion:
    """The same clip played `s` times faster (s > 1) or slower; resample afterwards for a fixed frame rate."""
    if not s > 0:
        raise SmagaError(f"motion {motion.name!r}: time scale must be positive, got {s}")
    return replace(motion, times=motion.times / s, fps=motion.fps * s)


def with_rest_prefix(motion: Motion, settle_frames: int, blend_frames: int) -> Motion:
    """Rest pose for `settle_frames`, a slerp into the first frame over `blend_frames`, then the clip.

    The rest frames are exactly zero rotations and zero translation (the rig's rest pose, root at its rest
    position), so a garment can settle on the canonical body. Blend frame k (0-based) uses weight
    (k + 1) / (blend_frames + 1): neither end is repeated. The motion must be uniform (call `resample` first).
    """
    assert settle_frames >= 0 and blend_frames >= 0, f"settle {settle_frames}, blend {blend_frames} must be >= 0"
    if motion.num_frames == 0 or not motion.is_uniform():
        raise SmagaError(f"motion {motion.name!r}: rest prefix needs a non-empty uniform clip (resample first)")
    J = len(motion.joint_names)
    rest_rot = np.zeros((settle_frames, J, 3), np.float32)
    rest_tr = np.zeros((settle_frames, 3), np.float32)
    a = np.arange(1, blend_frames + 1, dtype=np.float64) / (blend_frames + 1)
    q1 = axis_angle_to_quat(torch.from_numpy(motion.rotations[0].astype(np.float64)))  # [J, 4]
    q1 = q1[None].expand(blend_frames, -1, -1)
    q0 = torch.zeros_like(q1)
    q0[..., 0] = 1.0
    blend_rot = quat_to_axis_angle(quat_slerp(q0, q1, torch.from_numpy(a)[:, None].expand(-1, J))).numpy()
    blend_tr = a[:, None] * motion.transl[0][None].astype(np.float64)
    rot = np.concatenate([rest_rot, blend_rot.astype(np.float32), motion.rotations], 0)
    tr = np.concatenate([rest_tr, blend_tr.astype(np.float32), motion.transl], 0)
    return Motion(motion.joint_names, rot, tr, motion.fps, None, motion.name)


def remove_drift(motion: Motion) -> Motion:
    """The clip without its linear horizontal root drift: transl_xy(t) - v t, v the least-squares velocity.

    A constant velocity changes no acceleration, so the garment's dynamics are those of the original clip (a
    Galilean frame change) while the subject stays in place for a camera framed on it. The first frame keeps
    its position (the rest prefix blends into it).
    """
    if motion.num_frames < 2:
        return replace(motion, transl=motion.transl.copy())
    t = motion.times - motion.times.mean()
    xy = motion.transl[:, :2].astype(np.float64)
    velocity = (t[:, None] * (xy - xy.mean(0))).sum(0) / (t**2).sum()
    transl = motion.transl.astype(np.float64)
    transl[:, :2] -= (motion.times - motion.times[0])[:, None] * velocity
    return replace(motion, transl=transl.astype(np.float32))


def mirror_partners(joint_names: list[str]) -> list[int]:
    """For each joint, the index of its left/right mirror image (itself on the midline).

    Partners are found by name: Left <-> Right, left <-> right, and a leading L <-> R before a capital (CMU's
    LHipJoint, LThumb).
    """
    index = {n: i for i, n in enumerate(joint_names)}

    def swap(name: str) -> str:
        for a, b in (("Left", "Right"), ("left", "right")):
            if a in name:
                return name.replace(a, b)
            if b in name:
                return name.replace(b, a)
        if len(name) > 1 and name[0] in "LR" and name[1].isupper():
            return {"L": "R", "R": "L"}[name[0]] + name[1:]
        return name

    partners = []
    for name in joint_names:
        other = swap(name)
        if other not in index:
            raise SmagaError(f"mirror: joint {name!r} has no partner {other!r} in the rig")
        partners.append(index[other])
    return partners


def mirror(motion: Motion) -> Motion:
    """The clip mirrored through the body's sagittal plane (x = rest root x; the rig faces -Y, x is lateral).

    Reflection M = diag(-1, 1, 1): each joint takes its partner's local rotation conjugated by M, which in
    axis-angle is (w_x, -w_y, -w_z) (a rotation's axis is a pseudo-vector); the root translation's x flips.
    Valid for a rig whose rest pose is symmetric about that plane, as the anny rig is (tests/body).
    """
    partners = mirror_partners(motion.joint_names)
    rotations = motion.rotations[:, partners] * np.array([1.0, -1.0, -1.0], np.float32)
    transl = motion.transl * np.array([-1.0, 1.0, 1.0], np.float32)
    return replace(motion, rotations=rotations, transl=transl, name=f"{motion.name}_mirror")
