"""Motion features of the root (pelvis) per training frame, for the motion-driven residual (`residual: motion`).

A garment's swing is the damped response of cloth hung from the pelvis to the pelvis's own motion, so a
residual that is a fixed linear function of the pelvis's recent motion, `delta(x, t) = sum_k z_k(t) B_k(x)`,
can carry the swing while leaving no frame a freedom of its own (no per-frame depth to fit one view with).
The features z(t), all in the root's frame (its rotation relative to the canonical frame undone, so they live in
canonical space like the offsets they scale):

- the root's linear and angular velocity (central differences within a sequence, one-sided at its ends),
- their exponential moving averages over `taus` frames each (a damped spring's response is a convolution of its
  driving motion's history; a few time constants span it linearly),
- the direction of gravity (a tilted pelvis tilts the skeleton-warped skirt; the cloth keeps hanging down).

Each feature has its canonical-frame value subtracted, so the canonical frame's residual is zero by construction,
and is scaled to unit standard deviation over the training frames (a feature constant over them is zero).
Measured on skirt_long's ground truth (docs/pgi.md "A motion-driven residual"): a per-vertex linear map of these
features explains the skirt's swing past the skeleton from 4.7 / 19.8 cm (median / p90) to 2.1 / 6.7 cm on
held-out frames.
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from smaga.nerf4d.warp import SkeletonWarp

GRAVITY = np.array([0.0, 0.0, -1.0])  # world z up (docs/conventions.md)
_CHANNELS = 6  # linear and angular velocity, 3 each


def n_features(taus: list[float]) -> int:
    """Number of motion features for moving-average time constants `taus`."""
    return _CHANNELS * (1 + len(taus)) + 3


def root_velocities(R: np.ndarray, p: np.ndarray, lengths: list[int]) -> np.ndarray:
    """[F, 6] the root's linear (m/frame) and angular (rad/frame) velocity in its own frame.

    R [F, 3, 3] root rotations, p [F, 3] root positions; `lengths` split the F frames into sequences, which never
    difference across their boundary."""
    F_ = len(R)
    assert R.shape == (F_, 3, 3) and p.shape == (F_, 3), f"R {R.shape}, p {p.shape}"
    assert sum(lengths) == F_, f"sequence lengths {lengths} do not add up to {F_} frames"
    out = np.zeros((F_, _CHANNELS))
    start = 0
    for n in lengths:
        for j in range(n):
            a, b = start + max(j - 1, 0), start + min(j + 1, n - 1)
            if b == a:  # a one-frame sequence has no motion
                continue
            out[start + j, :3] = R[start + j].T @ (p[b] - p[a]) / (b - a)
            out[start + j, 3:] = Rotation.from_matrix(R[a].T @ R[b]).as_rotvec() / (b - a)
        start += n
    return out


def moving_average(x: np.ndarray, tau: float, lengths: list[int]) -> np.ndarray:
    """[F, C] causal exponential moving average e_t = e_{t-1} + (x_t - e_{t-1}) / tau within each sequence,
    started at the sequence's first value (the garment taken as settled into its first motion)."""
    assert tau >= 1, f"tau {tau} < 1 frame"
    out = np.empty_like(x)
    start = 0
    for n in lengths:
        e = x[start].copy()
        for t in range(start, start + n):
            e = e + (x[t] - e) / tau
            out[t] = e
        start += n
    return out


def motion_features(warp: SkeletonWarp, lengths: list[int], taus: list[float]) -> torch.Tensor:
    """[F, n_features(taus)] float32 features of the warp's frames (split into sequences of `lengths`)."""
    M = warp.M.double().cpu().numpy()[:, warp.root]  # canonical -> frame map of the root bone
    R, p = M[:, :3, :3], warp.joints.double().cpu().numpy()[:, warp.root]
    vel = root_velocities(R, p, lengths)
    parts = [vel] + [moving_average(vel, tau, lengths) for tau in taus]
    parts.append(np.einsum("fji,j->fi", R, GRAVITY))  # R^T g
    z = np.concatenate(parts, 1)
    z = z - z[0]
    std = z.std(0)
    z = np.where(std > 1e-8, z / np.maximum(std, 1e-8), 0.0)
    return torch.as_tensor(z, dtype=torch.float32)
