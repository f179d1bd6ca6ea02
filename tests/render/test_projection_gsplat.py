"""Projection and SH colour against gsplat 1.5.3's pure-torch reference functions (CPU)."""

from __future__ import annotations

import pytest
import torch

from smaga.render import _projection

from .conftest import edge_scene, random_scene

gsplat_torch = pytest.importorskip("gsplat.cuda._torch_impl")


@pytest.mark.parametrize("which", ["random", "edge"])
def test_projection_matches_gsplat(which):
    params, viewmat, K, size = random_scene(3000, 64, seed=2) if which == "random" else edge_scene()
    means, quats, scales = params[:3]
    vm, Ks = torch.stack([viewmat, viewmat @ torch.linalg.inv(viewmat) @ viewmat]), torch.stack([K, K])
    vm[1, 0, 3] += 0.3  # a second, shifted camera
    ours = _projection.project(means, quats, scales, vm, Ks, size, size + 8)
    covars, _ = gsplat_torch._quat_scale_to_covar_preci(quats, scales, compute_preci=False)
    radii, means2d, depths, conics, _ = gsplat_torch._fully_fused_projection(means, covars, vm, Ks, size, size + 8)
    vis = (radii > 0).all(-1)
    assert vis.sum() > 10
    torch.testing.assert_close(ours.depths, depths, rtol=1e-6, atol=1e-6)
    torch.testing.assert_close(ours.means2d[vis], means2d[vis], rtol=1e-5, atol=1e-4)
    torch.testing.assert_close(ours.conics[vis], conics[vis], rtol=1e-4, atol=1e-6)
    # radii are ceil()s: a last-bit difference may move one of them by a pixel, rarely
    assert (ours.radii != radii).any(-1).float().mean() < 2e-3
    assert (ours.radii - radii).abs().max() <= 1


def test_sh_matches_gsplat():
    g = torch.Generator().manual_seed(0)
    dirs = torch.nn.functional.normalize(torch.randn(50, 3, generator=g), dim=-1)
    coeffs = torch.randn(50, 16, 3, generator=g)
    for degree in range(4):
        ours = (_projection.sh_bases(degree, dirs)[..., None] * coeffs[:, : (degree + 1) ** 2]).sum(-2)
        ref = gsplat_torch._spherical_harmonics(degree, dirs, coeffs)
        torch.testing.assert_close(ours, ref, rtol=1e-5, atol=1e-6)
