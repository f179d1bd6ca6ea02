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


def _mlp(n_in: int, hidden: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU(), nn.Linear(hidden, n_out))


class CanonicalField(nn.Module):
    """Time-dependent canonical density (1/m) and colour: multi-scale HexPlanes + one MLP whose first output is
    a log density (truncated exp) and the other three the colour's logits."""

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


class OffsetVolume(nn.Module):
    """Residual offset (metres) per canonical position and time: a coarse 3D offset grid per time slice.

    delta(x, t) = lerp over the two nearest time slices of the trilinear offset at x. The slices sit side by
    side along the last axis of one [1, 3, R, R, T*R] volume so one grid_sample call reads them all; a
    point's x never leaves its slice, so neighbouring slices do not bleed into each other. Far cheaper per
    point than a HexPlane + MLP (two trilinear reads of 3 channels), and it starts at zero: training begins
    from the pure skeleton warp. Slice 0 (t = -1, the canonical frame) is held at zero, so the canonical
    frame's deformation is the identity by construction.
    """

    def __init__(self, res: int, time_res: int) -> None:
        super().__init__()
        assert res >= 2 and time_res >= 1, f"res {res}, time_res {time_res}"
        self.res, self.time_res = res, max(time_res, 2)
        self.volume = nn.Parameter(torch.zeros(1, 3, res, res, self.time_res * res))
        free = torch.ones(1, 1, 1, 1, self.time_res * res)
        free[..., :res] = 0.0
        self.register_buffer("free", free)

    def forward(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """x [n, 3], t [n] in [-1, 1] -> offset [n, 3] in metres."""
        assert x.ndim == 2 and x.shape[1] == 3, f"x {tuple(x.shape)} != [n, 3]"
        assert t.shape == (x.shape[0],), f"t {tuple(t.shape)} != [{x.shape[0]}]"
        R, T = self.res, self.time_res
        ts = ((t + 1) * 0.5 * (T - 1)).clamp(0, T - 1)
        t0 = ts.detach().floor().clamp(max=T - 2)
        frac = (ts - t0)[:, None]
        xpix = ((x[:, 0] + 1) * 0.5 * (R - 1)).clamp(0, R - 1)  # pixel units inside one slice
        out = 0.0
        volume = self.volume * self.free  # once per call: the volume is far larger than a batch's points
        for k, w in ((0, 1 - frac), (1, frac)):
            wx = ((t0 + k) * R + xpix) / (T * R - 1) * 2 - 1  # back to [-1, 1] over the whole strip
            grid = torch.stack([wx, x[:, 1], x[:, 2]], -1)[None, :, None, None]  # [1, n, 1, 1, 3] (W, H, D)
            v = F.grid_sample(volume, grid, mode="bilinear", padding_mode="border", align_corners=True)
            out = out + w * v[0, :, :, 0, 0].T
        return out

    def slices(self) -> torch.Tensor:
        """[3, R(z), R(y), T, R(x)] view of the volume."""
        R, T = self.res, self.time_res
        return (self.volume * self.free)[0].reshape(3, R, R, T, R)

    def tv(self) -> torch.Tensor:
        """Mean squared spatial neighbour difference of the offsets (within each time slice)."""
        v = self.slices()
        return sum((d[1:] - d[:-1]).pow(2).mean() for d in (v.movedim(a, 0) for a in (1, 2, 4)))

    def time_smoothness(self) -> torch.Tensor:
        """Mean squared second difference of the offsets along time."""
        v = self.slices()
        if v.shape[3] < 3:
            return v.sum() * 0.0
        return (v[:, :, :, 2:] - 2 * v[:, :, :, 1:-1] + v[:, :, :, :-2]).pow(2).mean()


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
