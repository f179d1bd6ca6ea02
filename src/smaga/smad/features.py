"""Velocity encoding (finite-difference velocity history + training noise) and the pose-window embedding e_i."""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor, nn

from smaga.smad.graph_network import mlp


def push_velocity(hist: Tensor, v: Tensor) -> Tensor:
    """New history [M, tau, 3] (newest first) after the finite-difference velocity v [M, 3]; tau = 0 is a no-op."""
    assert hist.ndim == 3 and hist.shape[2] == 3 and v.shape == (hist.shape[0], 3), (
        f"hist {tuple(hist.shape)}, v {tuple(v.shape)}")
    if hist.shape[1] == 0:
        return hist
    return torch.cat([v[:, None], hist[:, :-1]], 1)


def random_walk_noise(shape: tuple[int, int, int], std: float, generator: torch.Generator,
                      dtype: torch.dtype = torch.float32) -> Tensor:
    """Noise [M, tau, 3] for a newest-first velocity history, a random walk from the oldest entry.

    Each of the tau increments has variance std^2 / tau, so the newest velocity's noise has variance std^2
    (LTS noise_utils): the network sees histories that drift the way its own rollouts drift, which is what
    keeps long rollouts stable, while the most recent velocity is perturbed by a known amount.
    """
    M, tau, _ = shape
    if tau == 0 or std == 0:
        return torch.zeros(shape, dtype=dtype)
    steps = torch.randn(shape, generator=generator, dtype=dtype) * (std / np.sqrt(tau))
    return steps.flip(1).cumsum(1).flip(1)


def pose_window(pose6d: Tensor, frame: int, window: int) -> Tensor:
    """Local-rotation features [J, window * 6] of frames frame-window+2 .. frame+1 (clamped to the sequence).

    The window ends at the step's target frame t+1: the pose the nodes are being driven to is known.
    """
    T, J, _ = pose6d.shape
    idx = torch.clamp(torch.arange(frame - window + 2, frame + 2), 0, T - 1)
    return pose6d[idx].permute(1, 0, 2).reshape(J, window * 6)


class PoseEmbedding(nn.Module):
    """e_i = sum_j W_ij MLP([window of joint j's rotations, one-hot j, root motion]).

    One MLP embeds every joint's window of local rotations together with the root's fictitious-force inputs;
    each node then reads the embedding of the bones that drive it through its skinning weights, so e_i is
    local (a hip swing reaches the skirt, not the head) at the cost of J rather than M MLP evaluations.
    """

    def __init__(self, n_joints: int, window: int, n_globals: int, latent: int, out: int, layers: int) -> None:
        super().__init__()
        self.n_joints, self.window = n_joints, window
        self.net = mlp(window * 6 + n_joints + n_globals, latent, out, layers)
        self.register_buffer("onehot", torch.eye(n_joints), persistent=False)

    def forward(self, window_feats: Tensor, globals_: Tensor, weights: Tensor) -> Tensor:
        """window_feats [J, window*6], globals_ [G], weights [M, J] -> e [M, out]."""
        J = self.n_joints
        assert window_feats.shape == (J, self.window * 6), f"window {tuple(window_feats.shape)} != ({J}, {self.window * 6})"
        assert weights.ndim == 2 and weights.shape[1] == J, f"weights {tuple(weights.shape)} != [M, {J}]"
        inp = torch.cat([window_feats, self.onehot, globals_[None].expand(J, -1)], -1)
        return weights @ self.net(inp)
