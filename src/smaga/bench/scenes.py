"""Seeded random scenes shaped like an avatar: a body-sized cloud of Gaussians in front of one camera."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

BODY_HEIGHT = 1.7  # metres
SKIN_AREA = 1.8  # m^2: the Gaussians' footprint is set so that N of them roughly tile this much surface


@dataclass
class Scene:
    means: Tensor  # [N, 3] world, z up, body facing -Y
    quats: Tensor  # [N, 4] w x y z (unnormalised)
    scales: Tensor  # [N, 3] metres
    opacities: Tensor  # [N] in (0, 1)
    colors: Tensor  # [N, 3]
    viewmat: Tensor  # [4, 4] world-to-camera (OpenCV axes)
    K: Tensor  # [3, 3]
    width: int
    height: int

    def params(self) -> list[Tensor]:
        """The five differentiable Gaussian inputs, in `render` order."""
        return [self.means, self.quats, self.scales, self.opacities, self.colors]


def front_camera(size: int, distance: float = 3.0, dtype: torch.dtype = torch.float32) -> tuple[Tensor, Tensor]:
    """A camera `distance` m in front of the body (on -Y, looking +Y), the body filling ~85% of the height."""
    R = torch.tensor([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]], dtype=dtype)  # rows: x_c, y_c, z_c
    centre = torch.tensor([0.0, -distance, BODY_HEIGHT / 2], dtype=dtype)
    viewmat = torch.eye(4, dtype=dtype)
    viewmat[:3, :3], viewmat[:3, 3] = R, -R @ centre
    f = 0.85 * size * distance / BODY_HEIGHT
    K = torch.tensor([[f, 0.0, size / 2], [0.0, f, size / 2], [0.0, 0.0, 1.0]], dtype=dtype)
    return viewmat, K


def avatar_scene(n: int, size: int, seed: int = 0, dtype: torch.dtype = torch.float32) -> Scene:
    """N Gaussians, 80% on the surface of a body-sized ellipsoid (0.25 x 0.15 x 0.85 m), 20% inside it."""
    g = torch.Generator().manual_seed(seed)
    axes = torch.tensor([0.25, 0.15, BODY_HEIGHT / 2], dtype=torch.float64)
    d = torch.nn.functional.normalize(torch.randn(n, 3, generator=g, dtype=torch.float64), dim=-1)
    r = torch.where(torch.rand(n, generator=g) < 0.8, 1.0, torch.rand(n, generator=g, dtype=torch.float64) ** (1 / 3))
    means = d * r[:, None] * axes + torch.tensor([0.0, 0.0, BODY_HEIGHT / 2], dtype=torch.float64)
    spacing = math.sqrt(SKIN_AREA / n)
    scales = 0.6 * spacing * torch.exp(0.3 * torch.randn(n, 3, generator=g, dtype=torch.float64))
    quats = torch.randn(n, 4, generator=g, dtype=torch.float64)
    opacities = 0.3 + 0.69 * torch.rand(n, generator=g, dtype=torch.float64)
    colors = torch.rand(n, 3, generator=g, dtype=torch.float64)
    viewmat, K = front_camera(size, dtype=dtype)
    cast = [t.to(dtype) for t in (means, quats, scales, opacities, colors)]
    return Scene(*cast, viewmat, K, size, size)
