"""CPU-friendly space-time fields: K-Planes / HexPlane feature planes decoded by tiny MLPs.

A point (x, y, z, t), all normalised to [-1, 1], reads six planes (xy, xz, yz, xt, yt, zt); their features
are multiplied (K-Planes' Hadamard product). Spatial planes start uniform in [0.1, 0.5] and space-time planes
at 1, so every field starts static in time and the time planes only move where the images ask for it.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

_SPACE_PAIRS = ((0, 1), (0, 2), (1, 2))  # (a, b): plane indexed by coordinate a along W and b along H


class HexPlane(nn.Module):
    """Six feature planes: spatial [3, C, R, R] and space-time [3, C, T, R] (time along H)."""

    def __init__(self, res: int, time_res: int, features: int) -> None:
        super().__init__()
        assert res >= 2 and time_res >= 1 and features >= 1, f"res {res}, time_res {time_res}, features {features}"
        self.space = nn.Parameter(torch.empty(3, features, res, res).uniform_(0.1, 0.5))
        self.time = nn.Parameter(torch.ones(3, features, max(time_res, 2), res))

    def forward(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """x [n, 3], t [n] in [-1, 1] -> features [n, C]."""
        assert x.ndim == 2 and x.shape[1] == 3, f"x {tuple(x.shape)} != [n, 3]"
        assert t.shape == (x.shape[0],), f"t {tuple(t.shape)} != [{x.shape[0]}]"
        space = torch.stack([torch.stack([x[:, a], x[:, b]], -1) for a, b in _SPACE_PAIRS])  # [3, n, 2]
        time = torch.stack([torch.stack([x[:, a], t], -1) for a in range(3)])  # [3, n, 2]
        fs = F.grid_sample(self.space, space[:, :, None], mode="bilinear", padding_mode="border", align_corners=True)
        ft = F.grid_sample(self.time, time[:, :, None], mode="bilinear", padding_mode="border", align_corners=True)
        return (fs.prod(0) * ft.prod(0))[..., 0].T  # [C, n, 1] -> [n, C]

    def tv(self) -> torch.Tensor:
        """Mean squared neighbour difference of the spatial planes."""
        p = self.space
        return (p[..., 1:, :] - p[..., :-1, :]).pow(2).mean() + (p[..., :, 1:] - p[..., :, :-1]).pow(2).mean()

    def time_smoothness(self) -> torch.Tensor:
        """Mean squared second difference along time (K-Planes' smoothness: no jerks between frames)."""
        p = self.time
        if p.shape[2] < 3:
            return p.sum() * 0.0
        return (p[:, :, 2:] - 2 * p[:, :, 1:-1] + p[:, :, :-2]).pow(2).mean()

    def time_l1(self) -> torch.Tensor:
        """Mean |time plane - 1|: the field stays static unless the data needs it to change."""
        return (self.time - 1.0).abs().mean()


def _mlp(n_in: int, hidden: int, n_out: int, zero_last: bool = False) -> nn.Sequential:
    net = nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU(), nn.Linear(hidden, n_out))
    if zero_last:
        nn.init.zeros_(net[2].weight)
        nn.init.zeros_(net[2].bias)
    return net


class CanonicalField(nn.Module):
    """Time-dependent canonical density (1/m) and colour: multi-scale HexPlanes + one MLP."""

    def __init__(self, plane_res: list[int], time_res: int, features: int, hidden: int) -> None:
        super().__init__()
        self.scales = nn.ModuleList([HexPlane(r, time_res, features) for r in plane_res])
        self.mlp = _mlp(features * len(plane_res), hidden, 4)
        # start nearly transparent (sigma ~ 1/m) so early rays see through the hull rather than a wall
        nn.init.constant_(self.mlp[2].bias[:1], 0.0)

    def features(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        return torch.cat([s(x, t) for s in self.scales], -1)

    def forward(self, x: torch.Tensor, t: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x [n, 3], t [n] normalised -> density [n] (per metre, >= 0), rgb [n, 3] in (0, 1)."""
        h = self.mlp(self.features(x, t))
        return _trunc_exp(h[:, 0]), torch.sigmoid(h[:, 1:])

    def planes(self) -> list[HexPlane]:
        return list(self.scales)


class DeformField(nn.Module):
    """Residual offset (metres) from the skeleton-canonicalised point to the canonical point, per time."""

    def __init__(self, res: int, time_res: int, features: int, hidden: int = 32) -> None:
        super().__init__()
        self.plane = HexPlane(res, time_res, features)
        self.mlp = _mlp(features, hidden, 3, zero_last=True)  # zero: training starts from the skeleton warp

    def forward(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """x [n, 3], t [n] normalised -> offset [n, 3] in metres."""
        return self.mlp(self.plane(x, t))

    def planes(self) -> list[HexPlane]:
        return [self.plane]


class _TruncExp(torch.autograd.Function):
    """exp with its gradient clamped (Instant-NGP / K-Planes): no overflow from a large density logit."""

    @staticmethod
    def forward(ctx, x):  # type: ignore[override]
        ctx.save_for_backward(x)
        return torch.exp(x.clamp(max=15.0))

    @staticmethod
    def backward(ctx, g):  # type: ignore[override]
        (x,) = ctx.saved_tensors
        return g * torch.exp(x.clamp(-15, 15))


def _trunc_exp(x: torch.Tensor) -> torch.Tensor:
    return _TruncExp.apply(x)
