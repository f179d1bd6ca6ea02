"""Autoregressive rollouts: a training window (truncated BPTT) and a whole sequence (inference)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import torch
from torch import Tensor

from smaga.smad.driving import Driving
from smaga.smad.simulator import Evaluation, NodeGaussians, Smad, State


@dataclass
class Rollout:
    """What a rollout produced; `steps[k]` is the network evaluation of state k of the rollout."""

    gaussians: list[NodeGaussians] = field(default_factory=list)  # one per output frame
    frames: list[int] = field(default_factory=list)  # their frame indices within the sequence
    steps: list[tuple[State, Evaluation]] = field(default_factory=list)  # every evaluated state
    integrated: int = 0  # how many of `steps` had their acceleration integrated (the first ones)
    state: State | None = None  # the state at the last output frame


def rollout(sim: Smad, drv: Driving, state: State, n_frames: int, include_start: bool,
            noise: Callable[[], Tensor] | None = None) -> Rollout:
    """Roll the simulator forward from `state`, outputting `n_frames` frames.

    Frame t's Gaussians take their positions from state t and their appearance from U_psi(z, h(t)), so every
    output frame costs one network evaluation; its acceleration then moves the state to t + 1.

    Args:
        include_start: output the start frame itself (inference, from the rest state) or begin at the frame after
            it (training windows: the start state is detached, its frame was trained in the previous window).
        noise: draws velocity-history noise [M, tau_v, 3] per evaluation (training), or None.
    """
    assert n_frames >= 1, f"n_frames {n_frames} < 1"
    last = state.frame + n_frames - (1 if include_start else 0)
    assert last < drv.n_frames, f"rollout to frame {last} beyond the sequence ({drv.n_frames} frames)"
    out = Rollout()
    while True:
        ev = sim.evaluate(drv, state, noise() if noise is not None else None)
        out.steps.append((state, ev))
        if include_start or state.frame > out.steps[0][0].frame:
            out.gaussians.append(sim.gaussians(drv, state, ev.h))
            out.frames.append(state.frame)
        if len(out.gaussians) == n_frames:
            out.state = state
            return out
        state = sim.integrate(state, ev.accel, drv.dt)
        out.integrated += 1


@torch.no_grad()
def rollout_sequence(sim: Smad, drv: Driving) -> list[NodeGaussians]:
    """Every frame of a sequence, from its settled rest state, driven only by its poses (inference)."""
    return rollout(sim, drv, sim.initial_state(0), drv.n_frames, include_start=True).gaussians


@torch.no_grad()
def rollout_stream(sim: Smad, drv: Driving) -> Iterator[NodeGaussians]:
    """The frames of `rollout_sequence`, one at a time: a long motion's memory stays flat in its length."""
    state = sim.initial_state(0)
    for t in range(drv.n_frames):
        ev = sim.evaluate(drv, state, None)
        yield sim.gaussians(drv, state, ev.h)
        if t + 1 < drv.n_frames:
            state = sim.integrate(state, ev.accel, drv.dt)
