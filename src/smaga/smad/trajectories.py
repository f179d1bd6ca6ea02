"""Free node trajectories of the training clips: the warm-up's stand-in for the dynamics (ours; docs/smad.md).

During the warm-up the deformer is frozen, so with r = 0 the node colours are fitted on skinned nodes while
the cloth slides under them by up to the swing, and the skirt's pattern is averaged into a blur that gives
the rollout windows no gradient toward the swing. A free trajectory per training clip, the residual r_i(t) in
the root frame as piecewise-linear knots every `knot_every` frames (shared gradient between neighbouring
frames, smooth in time by construction), is fitted with the appearance from the same photometric loss plus
the paper's L_iso and L_damp on it. The dynamics phase then learns to reproduce it (`trajectory_loss`) while
the photometric loss keeps training everything. The trajectories are a training device only: rollouts at
inference are driven by poses alone.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


class FreeTrajectories(nn.Module):
    """Knots [K_c, M, 3] per clip c; r(c, t) interpolates linearly between knots t // k and t // k + 1.

    Knot 0 is held at zero: frame 0 of a clip is its settled rest state, where every rollout starts at r = 0, so
    a constant offset belongs to the nodes' canonical positions, not to the trajectory.
    """

    def __init__(self, n_frames: list[int], n_nodes: int, knot_every: int) -> None:
        super().__init__()
        assert knot_every >= 1, f"knot_every {knot_every} < 1"
        self.knot_every = int(knot_every)
        self.free = nn.ParameterList(
            nn.Parameter(torch.zeros(self.n_knots(T) - 1, n_nodes, 3)) for T in n_frames)
        self.n_frames = list(n_frames)

    def knots(self, clip: int) -> Tensor:
        """[K_c, M, 3] every knot of a clip, the zero rest knot first."""
        free = self.free[clip]
        return torch.cat([free.new_zeros(1, *free.shape[1:]), free])

    def n_knots(self, T: int) -> int:
        """Knots covering frames 0..T-1: one every knot_every frames, the last at or beyond T - 1."""
        return -(-(T - 1) // self.knot_every) + 1

    def residual(self, clip: int, t: int) -> Tensor:
        """[M, 3] residual of every node at frame t of a clip (root frame, metres)."""
        assert 0 <= t < self.n_frames[clip], f"frame {t} outside clip {clip} ({self.n_frames[clip]} frames)"
        k, f = divmod(t, self.knot_every)
        knots = self.knots(clip)
        if f == 0:
            return knots[k]
        w = f / self.knot_every
        return (1 - w) * knots[k] + w * knots[k + 1]

    def velocity(self, clip: int) -> Tensor:
        """[K_c - 1, M, 3] knot-to-knot velocities of a clip in metres per frame (zero for a one-knot clip)."""
        knots = self.knots(clip)
        return (knots[1:] - knots[:-1]) / self.knot_every


def trajectory_loss(r: Tensor, target: Tensor, scale: float) -> Tensor:
    """mean_i |(r_i - r*_i) / scale|^2 of rollout residuals r [M, 3] against the fitted trajectory r* [M, 3]."""
    assert r.shape == target.shape, f"r {tuple(r.shape)} != target {tuple(target.shape)}"
    return (((r - target) / scale) ** 2).sum(-1).mean()
