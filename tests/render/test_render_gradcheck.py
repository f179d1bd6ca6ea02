"""float64 finite-difference check of the hand-written C++ backward (the oracle's backward is autograd)."""

from __future__ import annotations

import torch

from smaga.bench.scenes import front_camera
from smaga.render import RenderConfig, render


def test_gradcheck_float64_cpp(cpp_ext):
    g = torch.Generator().manual_seed(0)
    n, size = 6, 16
    viewmat, K = front_camera(size, dtype=torch.float64)
    means = (torch.randn(n, 3, generator=g, dtype=torch.float64) * 0.15 + torch.tensor([0.0, 0.0, 0.85]))
    quats = torch.randn(n, 4, generator=g, dtype=torch.float64)
    scales = 0.05 + 0.05 * torch.rand(n, 3, generator=g, dtype=torch.float64)
    opac = 0.3 + 0.6 * torch.rand(n, generator=g, dtype=torch.float64)
    colors = torch.rand(n, 3, generator=g, dtype=torch.float64)
    bg = torch.tensor([0.3, 0.2, 0.1], dtype=torch.float64)
    cfg = RenderConfig(backend="cpp")

    def fn(means, quats, scales, opac, colors, bg):
        out = render(means, quats, scales, opac, colors, viewmat, K, size, size, bg, config=cfg)
        return out.image, out.alpha, out.depth

    inputs = [t.requires_grad_() for t in (means, quats, scales, opac, colors, bg)]
    assert fn(*inputs)[1].max() > 0.5, "the Gaussians should be on screen"
    assert torch.autograd.gradcheck(fn, inputs, eps=1e-6, atol=1e-5, rtol=1e-4)


def test_covars_render_as_their_rotation_and_scales_and_gradcheck(cpp_ext):
    """`covars` replaces quats and scales: the same covariance renders the same image, and the gradient
    with respect to the covariance's entries passes a float64 finite-difference check."""
    from smaga.render._projection import quat_to_rotmat

    g = torch.Generator().manual_seed(1)
    n, size = 6, 16
    viewmat, K = front_camera(size, dtype=torch.float64)
    means = torch.randn(n, 3, generator=g, dtype=torch.float64) * 0.15 + torch.tensor([0.0, 0.0, 0.85])
    quats = torch.randn(n, 4, generator=g, dtype=torch.float64)
    scales = 0.05 + 0.05 * torch.rand(n, 3, generator=g, dtype=torch.float64)
    opac = 0.3 + 0.6 * torch.rand(n, generator=g, dtype=torch.float64)
    colors = torch.rand(n, 3, generator=g, dtype=torch.float64)
    M = quat_to_rotmat(quats) * scales[:, None, :]
    covars = M @ M.transpose(1, 2)
    cfg = RenderConfig(backend="cpp")
    by_factors = render(means, quats, scales, opac, colors, viewmat, K, size, size, config=cfg)
    by_covars = render(means, None, None, opac, colors, viewmat, K, size, size, config=cfg, covars=covars)
    for name in ("image", "alpha", "depth", "radii"):
        torch.testing.assert_close(getattr(by_covars, name), getattr(by_factors, name), atol=1e-12, rtol=1e-10)

    def fn(means, covars):
        out = render(means, None, None, opac, colors, viewmat, K, size, size, config=cfg, covars=covars)
        return out.image, out.alpha, out.depth

    inputs = [means.requires_grad_(), covars.requires_grad_()]
    assert torch.autograd.gradcheck(fn, inputs, eps=1e-6, atol=1e-5, rtol=1e-4)
