"""Free warm-up trajectories (smaga.smad.trajectories); the trainer's use of them is in test_train.py."""

from __future__ import annotations

import pytest
import torch

from smaga.smad.trajectories import FreeTrajectories, trajectory_loss


def test_knots_cover_the_clip_and_interpolate_linearly():
    tr = FreeTrajectories([7, 1, 9], n_nodes=2, knot_every=3)
    assert [len(tr.knots(c)) for c in range(3)] == [3, 1, 4]  # frames 0,3,6 | 0 | 0,3,6,9
    with torch.no_grad():
        tr.free[0].copy_(torch.arange(1.0, 13.0).reshape(2, 2, 3))
    k = tr.knots(0).detach()
    assert torch.equal(k[0], torch.zeros(2, 3)) and torch.equal(tr.residual(0, 0), torch.zeros(2, 3))  # rest frame
    for t in range(7):  # oracle: numpy-style interpolation per coordinate
        lo, f = divmod(t, 3)
        want = k[lo] if f == 0 else k[lo] + (k[lo + 1] - k[lo]) * f / 3
        assert torch.allclose(tr.residual(0, t), want), t
    assert torch.allclose(tr.velocity(0), (k[1:] - k[:-1]) / 3)
    assert tr.velocity(1).shape == (0, 2, 3)
    with pytest.raises(AssertionError, match="outside clip"):
        tr.residual(0, 7)


def test_trajectory_loss_is_the_scaled_squared_error():
    r, target = torch.zeros(4, 3), torch.zeros(4, 3)
    target[0] = torch.tensor([0.3, 0.0, 0.4])  # |e| = 0.5 on one node of four
    assert torch.isclose(trajectory_loss(r, target, 0.5), torch.tensor(0.25))
