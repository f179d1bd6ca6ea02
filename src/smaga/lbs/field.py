"""Learned skinning-weight field over canonical space and the pose-conditioned non-rigid offset network."""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from smaga.lbs.template import Template


class SkinningField(nn.Module):
    """A voxel grid of per-joint weight logits, trilinearly interpolated, softmax over joints (GART).

    Initialised so that softmax(logits) at each voxel centre is close to the template's nearest-vertex
    weights there; the training loss keeps it close at the Gaussians (`SkinningConfig.reg_weight`).
    """

    def __init__(self, template: Template, resolution: int, padding: float, temperature: float) -> None:
        super().__init__()
        lo = template.vertices.min(0) - padding
        hi = template.vertices.max(0) + padding
        voxel = float((hi - lo).max()) / resolution
        dims = np.maximum(np.ceil((hi - lo) / voxel).astype(int), 2)  # (X, Y, Z)
        axes = [lo[k] + (np.arange(dims[k]) + 0.5) * voxel for k in range(3)]
        centres = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        w = template.nearest_weights(torch.as_tensor(centres, dtype=torch.float32))  # [X*Y*Z, J]
        # a flat [X*Y*Z, J] table indexed (x*Y + y)*Z + z: gathering 8 corners and index_add in the backward
        # is several times faster on CPU than grid_sample's 3D backward with J channels
        self.logits = nn.Parameter((temperature * w).contiguous())
        self.register_buffer("lo", torch.as_tensor(lo, dtype=torch.float32))
        self.register_buffer("voxel", torch.tensor(voxel, dtype=torch.float32))
        self.register_buffer("dims", torch.as_tensor(dims, dtype=torch.int64))

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        """Skinning weights of canonical points [N, 3] -> [N, J], rows sum to 1 (border-clamped outside)."""
        assert points.ndim == 2 and points.shape[1] == 3, f"points {tuple(points.shape)} != [N, 3]"
        # continuous voxel coordinates with voxel centres at integers, clamped to the grid (border padding)
        u = (points - self.lo) / self.voxel - 0.5
        u = torch.minimum(u.clamp_min(0.0), (self.dims - 1).to(u.dtype))
        base = u.detach().floor().long().clamp(max=(self.dims - 2).clamp_min(0))
        frac = u - base
        _, Y, Z = self.dims.tolist()
        out = 0.0
        for corner in range(8):
            bits = [(corner >> k) & 1 for k in range(3)]
            idx = ((base[:, 0] + bits[0]) * Y + (base[:, 1] + bits[1])) * Z + (base[:, 2] + bits[2])
            wgt = torch.ones_like(frac[:, 0])
            for k in range(3):
                wgt = wgt * (frac[:, k] if bits[k] else 1.0 - frac[:, k])
            out = out + wgt[:, None] * self.logits[idx]
        return torch.softmax(out, dim=-1)


def positional_encoding(x: torch.Tensor, frequencies: int) -> torch.Tensor:
    """NeRF encoding of [N, 3] -> [N, 3 + 6 * frequencies]: x, sin(2^k pi x), cos(2^k pi x)."""
    assert x.ndim == 2 and x.shape[1] == 3, f"x {tuple(x.shape)} != [N, 3]"
    feats = [x]
    for k in range(frequencies):
        feats += [torch.sin((2.0**k) * math.pi * x), torch.cos((2.0**k) * math.pi * x)]
    return torch.cat(feats, -1)


class NonRigidOffsets(nn.Module):
    """MLP(PE(x_c), embed(pose)) -> (dx [3], d log-scale [3], d rotation [3] axis-angle), in canonical space.

    The pose input is the local rotation matrices of every joint but the root, minus identity (so the rest
    pose is zero); the root's orientation is left out so the offsets depend on articulation only, as in
    3DGS-Avatar. The last layer starts at zero: training begins from pure LBS.
    """

    def __init__(self, n_joints: int, hidden: int, layers: int, frequencies: int, pose_latent: int) -> None:
        super().__init__()
        self.frequencies = frequencies
        self.pose_embed = nn.Linear(9 * (n_joints - 1), pose_latent)
        dims = [3 + 6 * frequencies + pose_latent] + [hidden] * layers
        body: list[nn.Module] = []
        for a, b in zip(dims[:-1], dims[1:]):
            body += [nn.Linear(a, b), nn.SiLU()]
        self.body = nn.Sequential(*body)
        self.head = nn.Linear(dims[-1], 9)
        nn.init.zeros_(self.head.weight)
        nn.init.zeros_(self.head.bias)

    def forward(self, points: torch.Tensor, pose: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """points [N, 3], pose [J, 3, 3] local rotations -> dx [N, 3], dlog_scale [N, 3], drot [N, 3]."""
        N = points.shape[0]
        assert points.shape == (N, 3), f"points {tuple(points.shape)} != [N, 3]"
        J = pose.shape[0]
        assert pose.shape == (J, 3, 3), f"pose {tuple(pose.shape)} != [J, 3, 3]"
        eye = torch.eye(3, dtype=pose.dtype, device=pose.device)
        z = self.pose_embed((pose[1:] - eye).reshape(-1))
        h = self.body(torch.cat([positional_encoding(points, self.frequencies), z.expand(N, -1)], -1))
        out = self.head(h)
        return out[:, :3], out[:, 3:6], out[:, 6:]
