"""gsplat on CUDA against the C++ CPU rasterizer (itself held to the pure-torch oracle, tests/render) on the same
scenes: images, alpha, depth and the gradient of every Gaussian input, at several Gaussian counts.

Tolerances: both follow gsplat's "classic" formulas, but gsplat runs float32 with fused multiply-adds and sums
gradients with atomics in no fixed order, so they agree to float32 noise, not to the last bit: images, alpha
and depth within 1e-4 of their range (a radius rounded one pixel apart moves a tile edge by far less), each
gradient within 1e-3 of its largest entry and pointing the same way (cosine > 0.9999).
"""

from __future__ import annotations

import pytest
import torch

from smaga.bench.scenes import avatar_scene
from smaga.render import RenderConfig, render
from tests.gpu.conftest import CUDA_ONLY

pytestmark = CUDA_ONLY

IMAGE_TOL, GRAD_TOL, GRAD_COS = 1e-4, 1e-3, 0.9999
NAMES = ("means", "quats", "scales", "opacities", "colors")


def _step(params, viewmat, K, size, device: str, backend: str):
    """Render on `device` with `backend`; a fixed random cotangent on image, alpha and depth; CPU results."""
    leaves = [p.detach().to(device).clone().requires_grad_() for p in params]
    bg = torch.tensor([0.2, 0.5, 0.9], device=device)
    cfg = RenderConfig(backend=backend, tile_size=16)  # gsplat's tile; the C++ backend takes any
    out = render(*leaves, viewmat.to(device), K.to(device), size, size, bg, config=cfg)
    assert out.backend == backend
    g = torch.Generator().manual_seed(0)
    images = {k: getattr(out, k) for k in ("image", "alpha", "depth")}
    weights = {k: torch.randn(t.shape, generator=g).to(device) for k, t in images.items()}
    loss = sum((t * weights[k]).sum() for k, t in images.items())
    grads = torch.autograd.grad(loss, leaves)
    return {k: t.detach().cpu() for k, t in images.items()}, [t.cpu() for t in grads]


@pytest.mark.parametrize("n", [1000, 10000, 40000])
def test_gsplat_matches_the_cpu_rasterizer(n):
    sc = avatar_scene(n, 128, seed=n)
    params, size = sc.params(), 128
    ours, ours_grads = _step(params, sc.viewmat, sc.K, size, "cpu", "cpp")
    theirs, their_grads = _step(params, sc.viewmat, sc.K, size, "cuda", "gsplat")
    for name in ours:
        scale = ours[name].abs().max().clamp(min=1e-12)
        err = ((theirs[name] - ours[name]).abs().max() / scale).item()
        assert err <= IMAGE_TOL, f"N={n} {name}: relative error {err:.3g} > {IMAGE_TOL}"
    for name, a, b in zip(NAMES, their_grads, ours_grads):
        assert b.abs().max() > 0, f"N={n} d {name}: the CPU gradient is all zero, the scene tests nothing"
        err = ((a - b).abs().max() / b.abs().max()).item()
        cos = torch.nn.functional.cosine_similarity(a.flatten().double(), b.flatten().double(), dim=0).item()
        assert err <= GRAD_TOL and cos > GRAD_COS, f"N={n} d {name}: relative error {err:.3g}, cosine {cos:.6f}"
