"""Skeleton-guided warps between the canonical space (the first training frame's world) and each frame.

The skeleton gives every bone j a rigid map M_tj = G_tj inv(G_cj) from the canonical frame c to frame t. A
point's weights come from its distance to the bones (smaga.body.bone_weights), never from a body mesh, so
points of a skirt or a coat get weights as readily as points on the skin.

Backward (observation -> canonical), the direction the NeRF needs: an observed point x is taken back by every
bone, y_j = inv(M_tj) x, and bone j's weight comes from the distance of y_j to bone j in the canonical pose
(equal to the distance of x to the posed bone, because each bone moves rigidly); x_c = sum_j w_j y_j.
Forward (canonical -> observation), used to carve the hull: x_t = sum_j w_j(x_c) M_tj x_c.
"""

from __future__ import annotations

import numpy as np
import torch

from smaga.body.bone_weights import bone_distances, bone_weights, weights_from_distances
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
        idx = torch.as_tensor(self.frames, dtype=torch.long)
        rot = axis_angle_to_matrix(torch.as_tensor(poses.rotations, dtype=torch.float64)[idx])
        joints, G = forward_kinematics(
            self.parents,
            torch.as_tensor(poses.rest_joints, dtype=torch.float64),
            rot,
            torch.as_tensor(poses.transl, dtype=torch.float64)[idx],
        )
        M = G @ torch.linalg.inv(G[0])[None]  # float64 so the inverse of a long chain stays exact
        self.joints_c = joints[0].float()
        self.M = M.float()
        self.M_inv = torch.linalg.inv(M).float()

    @property
    def n_views(self) -> int:
        return len(self.frames)

    def canonical_weights(self, x_c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """[N, 3] canonical points -> their k nearest bones [N, k] (long) and weights [N, k] (sparse form)."""
        w = bone_weights(x_c, self.joints_c, self.parents, self.k, self.sigma)
        val, idx = torch.topk(w, min(self.k, w.shape[1]), dim=1)
        return idx, val

    @torch.no_grad()
    def forward(
        self, x_c: torch.Tensor, v: int, weights: tuple[torch.Tensor, torch.Tensor] | None = None
    ) -> torch.Tensor:
        """Canonical points [N, 3] -> their position [N, 3] at view v (weights reusable across views)."""
        assert x_c.ndim == 2 and x_c.shape[1] == 3, f"x_c {tuple(x_c.shape)} != [N, 3]"
        idx, val = self.canonical_weights(x_c) if weights is None else weights
        blend = (val[..., None, None] * self.M[v, :, :3, :][idx]).sum(1)  # [N, 3, 4]
        return (blend[..., :3] @ x_c[..., None])[..., 0] + blend[..., 3]

    @torch.no_grad()
    def canonicalise(self, x: torch.Tensor, views: torch.Tensor) -> torch.Tensor:
        """Observed points [V, n, 3] of views [V] -> skeleton-canonicalised points [V, n, 3]."""
        assert x.ndim == 3 and x.shape[-1] == 3, f"x {tuple(x.shape)} != [V, n, 3]"
        assert views.shape == (x.shape[0],), f"views {tuple(views.shape)} != [{x.shape[0]}]"
        Minv = self.M_inv[views]  # [V, J, 4, 4]
        y = torch.einsum("vjab,vnb->vnja", Minv[..., :3, :3], x) + Minv[:, None, :, :3, 3]  # [V, n, J, 3]
        V, n, J, _ = y.shape
        d = bone_distances(y.reshape(V * n, J, 3), self.joints_c, self.parents)
        w = weights_from_distances(d, self.k, self.sigma).reshape(V, n, J, 1)
        return (w * y).sum(2)
