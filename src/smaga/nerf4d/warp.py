"""Skeleton-guided warps between the canonical space (the first training frame's world) and each frame.

The skeleton gives every bone j a rigid map M_tj = G_tj inv(G_cj) from the canonical frame c to frame t. A
point's weights come from its distance to the bones (smaga.body.bone_weights), never from a body mesh, so
points of a skirt or a coat get weights as readily as points on the skin.

Backward (observation -> canonical), the direction the NeRF needs: the weights of an observed point x come
from its distance to the posed bones of frame t (equal to the canonical point's distance to the canonical
bones, because each bone moves rigidly), and x_c = sum_j w_j inv(M_tj) x over its k nearest bones (blending
the per-bone canonical copies, which keeps the result on the right side of every joint).
Forward (canonical -> observation), used to carve the hull: x_t = sum_j w_j(x_c) M_tj x_c.
"""

from __future__ import annotations

import numpy as np
import torch

from smaga.body.bone_weights import bone_distances, sparse_weights
from smaga.body.rotations import axis_angle_to_matrix
from smaga.body.skeleton import forward_kinematics
from smaga.io.subject import Poses


class SkeletonWarp:
    """Per-frame bone maps of a list of frames, relative to the canonical frame (the first one).

    Attributes:
        frames: [F] global frame indices; view index v in the methods below is a position in this list.
        joints_c: [J, 3] canonical joint positions (float32).
        M: [F, J, 4, 4] canonical -> frame maps; M_inv their inverses.
    """

    def __init__(self, poses: Poses, frames: list[int], k: int, sigma: float) -> None:
        assert len(frames) > 0, "SkeletonWarp needs at least one frame"
        self.frames = list(frames)
        self.parents = np.asarray(poses.parents)
        self.k, self.sigma = k, sigma
        self.root = int(np.flatnonzero(self.parents < 0)[0])
        idx = torch.as_tensor(self.frames, dtype=torch.long)
        rot = axis_angle_to_matrix(torch.as_tensor(poses.rotations, dtype=torch.float64)[idx])
        joints, G = forward_kinematics(
            self.parents,
            torch.as_tensor(poses.rest_joints, dtype=torch.float64),
            rot,
            torch.as_tensor(poses.transl, dtype=torch.float64)[idx],
        )
        M = G @ torch.linalg.inv(G[0])[None]  # float64 so the inverse of a long chain stays exact
        self.joints = joints.float()  # [F, J, 3] posed joints of every frame
        self.joints_c = self.joints[0]
        self.M = M.float()
        self.M_inv = torch.linalg.inv(M).float()

    def to(self, device: torch.device) -> "SkeletonWarp":
        """Move the per-frame maps and joints to `device` (in place; returns self)."""
        self.joints, self.joints_c = self.joints.to(device), self.joints_c.to(device)
        self.M, self.M_inv = self.M.to(device), self.M_inv.to(device)
        return self

    @property
    def n_views(self) -> int:
        return len(self.frames)

    def weights(self, x: torch.Tensor, joints: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """[N, 3] points and the [J, 3] joints of their frame -> bones [N, k] (long) and weights [N, k]."""
        return sparse_weights(bone_distances(x, joints, self.parents), self.k, self.sigma)

    def canonical_weights(self, x_c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """[N, 3] canonical points -> their bones [N, k] (long) and weights [N, k]."""
        return self.weights(x_c, self.joints_c)

    @torch.no_grad()
    def forward(
        self, x_c: torch.Tensor, v: int, weights: tuple[torch.Tensor, torch.Tensor] | None = None
    ) -> torch.Tensor:
        """Canonical points [N, 3] -> their position [N, 3] at view v (weights reusable across views)."""
        assert x_c.ndim == 2 and x_c.shape[1] == 3, f"x_c {tuple(x_c.shape)} != [N, 3]"
        idx, val = self.canonical_weights(x_c) if weights is None else weights
        return _blend_apply(self.M[v], idx, val, x_c)

    @torch.no_grad()
    def canonicalise(self, x: torch.Tensor, views: torch.Tensor) -> torch.Tensor:
        """Observed points [V, n, 3] of views [V] -> skeleton-canonicalised points [V, n, 3]."""
        assert x.ndim == 3 and x.shape[-1] == 3, f"x {tuple(x.shape)} != [V, n, 3]"
        assert views.shape == (x.shape[0],), f"views {tuple(views.shape)} != [{x.shape[0]}]"
        out = torch.empty_like(x)
        for i, v in enumerate(views.tolist()):
            out[i] = _blend_apply(self.M_inv[v], *self.weights(x[i], self.joints[v]), x[i])
        return out


def _blend(M: torch.Tensor, idx: torch.Tensor, val: torch.Tensor) -> torch.Tensor:
    """[N, 3, 4] blended affine maps sum_k val_k M[idx_k] of per-bone maps M [J, 4, 4], bones idx [N, k]."""
    return (val[..., None, None] * M[:, :3, :][idx]).sum(1)


def _apply(blend: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """Affine maps [N, 3, 4] applied to points [N, 3]."""
    return (blend[..., :3] @ x[..., None])[..., 0] + blend[..., 3]


def _blend_apply(M: torch.Tensor, idx: torch.Tensor, val: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """sum_k val_k M[idx_k] x for per-bone maps M [J, 4, 4], bones idx [N, k], weights val [N, k], x [N, 3]."""
    return _apply(_blend(M, idx, val), x)
