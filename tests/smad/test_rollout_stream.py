"""`rollout_stream` yields the frames of `rollout_sequence`, one at a time (what `smaga animate` drives with)."""

from __future__ import annotations

import torch

from smaga.smad.rollout import rollout_sequence, rollout_stream
from tests.helpers.smad_scene import make_sim, randomise_outputs, spin_driving


def test_the_stream_equals_the_whole_rollout():
    sim, drv = make_sim(), spin_driving(24)
    randomise_outputs(sim)  # a deformer that moves the nodes, so the integration is exercised
    whole = rollout_sequence(sim, drv)
    streamed = list(rollout_stream(sim, drv))
    assert len(streamed) == len(whole) == 24
    for a, b in zip(whole, streamed):
        for field in ("means", "quats", "scales", "opacities", "colours"):
            torch.testing.assert_close(getattr(b, field), getattr(a, field), rtol=0, atol=0)
    moved = torch.stack([g.means for g in whole])
    assert (moved[1:] - moved[:-1]).abs().max() > 1e-4  # the test is not of a frozen rollout
