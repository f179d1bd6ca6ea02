"""Skeleton-guided warps between the canonical space (the first training frame's world) and each frame.

The skeleton gives every bone j a rigid map M_tj = G_tj inv(G_cj) from the canonical frame c to frame t. A
point's weights come from its distance to the bones (smaga.body.bone_weights), never from a body mesh, so
points of a skirt or a coat get weights as readily as points on the skin.

Backward (observation -> canonical), the direction the NeRF needs: the weights of an observed point x come
from its distance to the posed bones of frame t (equal to the canonical point's distance to the canonical
bones, because each bone moves rigidly), and x_c = sum_j w_j inv(M_tj) x over its k nearest bones (blending
the per-bone canonical copies, which keeps the result on the right side of every joint).
With `skirt` set, points away from the leg bones hand their leg weight to the root (a skirt hangs from
the waist; smaga.body.bone_weights.skirt_weights), so every blend has k + 1 entries, the last the root's.
Forward (canonical -> observation), used to carve the hull: x_t = sum_j w_j(x_c) M_tj x_c.
The camera centre carried by a point's own blend (`eyes` of `canonicalise`, `canonical_eye`) gives the view's
direction at that point in canonical space, which the across-view residual (smaga.nerf4d.model) needs.
"""

from __future__ import annotations

import numpy as np
import torch

from smaga.body.bone_weights import bone_distances, leg_bones, skirt_weights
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

    def __init__(self, poses: Poses, frames: list[int], k: int, sigma: float,
                 skirt: tuple[float, float] = (0.0, 0.0)) -> None:
        """skirt: (inner, outer) of `smaga.body.bone_weights.skirt_weights`; (0, 0) gives plain bone weights."""
        assert len(frames) > 0, "SkeletonWarp needs at least one frame"
        self.frames = list(frames)
        self.parents = np.asarray(poses.parents)
        self.k, self.sigma = k, sigma
        self.skirt = (float(skirt[0]), float(skirt[1]))
        self.legs = leg_bones(self.parents, poses.rest_joints)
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
        """[N, 3] points and the [J, 3] joints of their frame -> bones [N, k + 1] (long) and weights [N, k + 1]."""
        d = bone_distances(x, joints, self.parents)
        return skirt_weights(d, self.k, self.sigma, self.legs, self.root, *self.skirt)

    def canonical_weights(self, x_c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """[N, 3] canonical points -> their bones [N, k + 1] (long) and weights [N, k + 1]."""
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
    def canonicalise(
        self, x: torch.Tensor, views: torch.Tensor, eyes: torch.Tensor | None = None
    ) -> torch.Tensor | tuple[torch.Tensor, torch.Tensor]:
        """Observed points [V, n, 3] of views [V] -> skeleton-canonicalised points [V, n, 3].

        eyes: [V, 3] the views' camera centres; given, also returns each view's centre carried by each point's
        own blend [V, n, 3] (the ray through a point maps to the line through these two, to first order)."""
        assert x.ndim == 3 and x.shape[-1] == 3, f"x {tuple(x.shape)} != [V, n, 3]"
        assert views.shape == (x.shape[0],), f"views {tuple(views.shape)} != [{x.shape[0]}]"
        assert eyes is None or eyes.shape == (x.shape[0], 3), f"eyes {tuple(eyes.shape)} != [{x.shape[0]}, 3]"
        out = torch.empty_like(x)
        eye_out = torch.empty_like(x) if eyes is not None else None
        for i, v in enumerate(views.tolist()):
            blend = _blend(self.M_inv[v], *self.weights(x[i], self.joints[v]))
            out[i] = _apply(blend, x[i])
            if eye_out is not None:
                eye_out[i] = _apply(blend, eyes[i].expand_as(x[i]))
        return out if eye_out is None else (out, eye_out)

    @torch.no_grad()
    def canonical_eye(self, x_c: torch.Tensor, v: int, eye: torch.Tensor,
                      weights: tuple[torch.Tensor, torch.Tensor] | None = None) -> torch.Tensor:
        """Canonical points [N, 3] -> view v's camera centre eye [3] carried by each point's blend [N, 3]
        (canonical weights stand in for the posed ones, as in `forward`; reusable across views)."""
        blend = _blend(self.M_inv[v], *(self.canonical_weights(x_c) if weights is None else weights))
        return _apply(blend, eye.expand_as(x_c))


def _blend(M: torch.Tensor, idx: torch.Tensor, val: torch.Tensor) -> torch.Tensor:
    """[N, 3, 4] blended affine maps sum_k val_k M[idx_k] of per-bone maps M [J, 4, 4], bones idx [N, k]."""
    return (val[..., None, None] * M[:, :3, :][idx]).sum(1)


def _apply(blend: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """Affine maps [N, 3, 4] applied to points [N, 3]."""
    return (blend[..., :3] @ x[..., None])[..., 0] + blend[..., 3]


def _blend_apply(M: torch.Tensor, idx: torch.Tensor, val: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """sum_k val_k M[idx_k] x for per-bone maps M [J, 4, 4], bones idx [N, k], weights val [N, k], x [N, 3]."""
    return _apply(_blend(M, idx, val), x)
