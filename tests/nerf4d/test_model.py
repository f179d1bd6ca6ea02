import math

import numpy as np
import pytest
import torch

from smaga.nerf4d.hull import Grid
from smaga.nerf4d.model import FieldSpec, NeRF4D, distortion, render_rays


def test_distortion_matches_the_pairwise_sum():
    g = torch.Generator().manual_seed(0)
    w = torch.rand(5, 12, generator=g) / 6
    width = torch.rand(5, 12, generator=g) * 0.05 + 0.01
    mid = torch.cumsum(width, -1) - width / 2
    pair = (w[:, :, None] * w[:, None, :] * (mid[:, :, None] - mid[:, None, :]).abs()).sum((1, 2))
    torch.testing.assert_close(distortion(w, mid, width), pair + (w * w * width).sum(-1) / 3)


def test_distortion_prefers_one_surface():
    mid = torch.linspace(0.0, 1.0, 20)
    width = torch.full((20,), 0.05)
    one = torch.zeros(20)
    one[10] = 1.0
    two = torch.zeros(20)
    two[[3, 16]] = 0.5  # the same alpha split between two surfaces
    assert float(distortion(one, mid, width)) < float(distortion(two, mid, width))


class _IdentityWarp:
    def canonicalise(self, x: torch.Tensor, views: torch.Tensor) -> torch.Tensor:
        return x


@pytest.mark.parametrize("q", [0.1, 0.25, 0.5])
def test_front_depth_is_the_alpha_quantile_of_a_slab(q):
    # a homogeneous slab of density SIGMA from depth A on: the accumulated opacity at depth s is
    # 1 - exp(-SIGMA (s - A)), so q of the ray's alpha lies in front of A - ln(1 - q alpha) / SIGMA
    SIGMA, A, near, far, S = 5.0, 1.0, 0.5, 1.5, 2000
    model = NeRF4D(FieldSpec([4, 8], 2, 4, 8, 4), np.array([-1.0, -1, 0]), np.array([1.0, 1, 2]), 2)
    model.canonical = lambda x, v: ((x[:, 2] > A).float() * SIGMA, torch.zeros(len(x), 3))
    grid = Grid(lo=np.array([-1.0, -1.0, 0.0]), voxel=0.1, shape=(20, 20, 20))
    one = torch.ones(1, 1)
    out = render_rays(model, _IdentityWarp(), grid, torch.ones(grid.shape, dtype=torch.bool),  # type: ignore[arg-type]
                      torch.zeros(1, 1, 3), torch.tensor([[[0.0, 0.0, 1.0]]]), near * one, far * one,
                      torch.zeros(1, dtype=torch.long), S, with_colour=False, with_surface=True, front_quantile=q)
    alpha = 1 - math.exp(-SIGMA * (far - A))
    torch.testing.assert_close(out["alpha"], torch.tensor([[alpha]]), atol=1e-3, rtol=0)
    step = (far - near) / S
    expect = A - math.log(1 - q * alpha) / SIGMA
    assert abs(float(out["front_depth"]) - expect) < 2 * step
    median = A - math.log(1 - 0.5 * alpha) / SIGMA
    assert abs(float(out["depth"]) - median) < 2 * step
