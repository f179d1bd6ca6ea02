import torch

from smaga.nerf4d.model import distortion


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
