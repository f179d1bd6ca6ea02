"""A closed-form scene for the warp experiment's tests: a still skeleton (the identity warp), a hem swinging
sideways, and views that carry only what the warp needs."""

import numpy as np
import torch

from smaga.io.subject import Poses
from smaga.nerf4d import SkeletonWarp, Views

T = 12


def still_skeleton() -> SkeletonWarp:
    poses = Poses(["a", "b", "c"], np.array([-1, 0, 1]), np.array([[0, 0, 0.6], [0, 0, 1.0], [0, 0, 1.4]], np.float32),
                  np.zeros((T, 3, 3), np.float32), np.zeros((T, 3), np.float32))
    return SkeletonWarp(poses, list(range(T)), k=3, sigma=0.05)  # the identity at every frame


def swinging_vertices() -> tuple[np.ndarray, np.ndarray]:
    """[T, n, 3] points on a hem that swings sideways by 0.1 sin(t) m, and the swing [T, 3]."""
    rng = np.random.default_rng(0)
    rest = rng.uniform([-0.3, -0.3, 0.4], [0.3, 0.3, 0.8], (200, 3))
    swing = np.stack([0.1 * np.sin(np.linspace(0, np.pi, T)), np.zeros(T), np.zeros(T)], 1)
    return (rest[None] + swing[:, None]).astype(np.float32), swing


def views() -> Views:
    origins = torch.tensor([0.0, -5.0, 1.0]).expand(T, 3)
    return Views([None] * T, torch.arange(T), torch.zeros(T, 1, 1, 3), torch.zeros(T, 1, 1), origins,
                 torch.zeros(T, 1, 3))
