"""The C++ backend against the pure-torch oracle: images, alpha, depth and every gradient."""

from __future__ import annotations

import pytest
import torch

from smaga.render import RenderConfig, render
from smaga.render import _projection, _torch_impl
from smaga.render._wrapper import bin_tiles_cpp

from .conftest import edge_scene, random_scene

TOL = 1e-5  # max |cpp - torch| <= TOL * max |torch|, per tensor


def assert_rel(actual: torch.Tensor, expected: torch.Tensor, name: str, tol: float = TOL) -> None:
    scale = expected.abs().max().clamp(min=1e-12)
    err = ((actual - expected).abs().max() / scale).item()
    assert err <= tol, f"{name}: relative error {err:.3g} > {tol} (max |ref| = {scale.item():.3g})"


def run(params, viewmat, K, size, backend, bg=None, cot_seed=0, **cfg):
    leaves = [p.detach().clone().requires_grad_() for p in params]
    out = render(*leaves, viewmat, K, size, size, bg, config=RenderConfig(backend=backend, **cfg))
    g = torch.Generator().manual_seed(cot_seed)
    loss = sum((t * torch.randn(t.shape, generator=g, dtype=t.dtype)).sum() for t in (out.image, out.alpha, out.depth))
    grads = torch.autograd.grad(loss, leaves)
    return out, grads


NAMES = ("means", "quats", "scales", "opacities", "colors")


def compare(params, viewmat, K, size, bg=None, **cfg):
    out_c, g_c = run(params, viewmat, K, size, "cpp", bg, **cfg)
    out_t, g_t = run(params, viewmat, K, size, "torch", bg, **cfg)
    assert out_c.backend == "cpp" and out_t.backend == "torch"
    for name in ("image", "alpha", "depth"):
        assert_rel(getattr(out_c, name), getattr(out_t, name), name)
    for name, a, b in zip(NAMES, g_c, g_t):
        assert b.abs().max() > 0, f"{name}: oracle gradient is all zero, the scene tests nothing"
        assert_rel(a, b, f"d {name}")
    return out_c


@pytest.mark.parametrize("seed,n,size", [(0, 300, 32), (1, 2000, 64)])
def test_random_scenes_match_oracle(cpp_ext, seed, n, size):
    params, viewmat, K, size = random_scene(n, size, seed)
    compare(params, viewmat, K, size, bg=torch.tensor([0.2, 0.5, 0.9]))


def test_edge_cases_match_oracle(cpp_ext):
    params, viewmat, K, size = edge_scene()
    out = compare(params, viewmat, K, size, bg=torch.tensor([1.0, 1.0, 1.0]))
    assert out.alpha.max() > 0.999, "the deep stack should drive transmittance to the early-stop threshold"
    assert (out.radii[:4] == 0).all() and (out.radii[4:8] == 0).all(), "behind / off-screen not culled"


@pytest.mark.parametrize("mode,tile", [("inria", 8), ("classic", 16), ("classic", 5)])
def test_modes_and_tile_sizes_match_oracle(cpp_ext, mode, tile):
    params, viewmat, K, size = random_scene(400, 40, seed=3)
    compare(params, viewmat, K, size, mode=mode, tile_size=tile)


def test_binning_matches_oracle(cpp_ext):
    params, viewmat, K, size = random_scene(1500, 64, seed=4)
    means, quats, scales = params[:3]
    p = _projection.project(means, quats, scales, viewmat[None], K[None], size, size)
    toff, pairs, goff, gpairs = bin_tiles_cpp(p.means2d, p.radii, p.depths, size, size, 8)
    ref_off, ref_pairs = _torch_impl.bin_tiles(p.means2d, p.radii, p.depths, size, size, 8)
    assert torch.equal(toff.long(), ref_off) and torch.equal(pairs.long(), ref_pairs)
    assert torch.equal(pairs[gpairs.long()].long(), torch.repeat_interleave(torch.arange(1500), goff.diff()))


def test_multi_camera_equals_single_cameras(cpp_ext):
    params, viewmat, K, size = random_scene(500, 32, seed=5)
    vm2 = viewmat.clone()
    vm2[0, 3] += 0.2
    both = render(*params, torch.stack([viewmat, vm2]), torch.stack([K, K]), size, size)
    for i, vm in enumerate((viewmat, vm2)):
        one = render(*params, vm, K, size, size)
        assert torch.equal(both.image[i], one.image)


def test_needles_match_oracle(cpp_ext):
    """Thin, tilted Gaussians: each pair walks only its ellipse's box of the tile (csrc/common.h pair_span),
    so a box drawn too tight drops pixels the oracle composites."""
    # float64: the needles' scale gradients are ill-conditioned enough that float32 rounding alone reaches TOL,
    # while a pixel the box drops moves a sum by a whole pair's share
    params, viewmat, K, size = random_scene(600, 48, seed=7, dtype=torch.float64)
    means, quats, scales, opac, colors = params
    g = torch.Generator().manual_seed(8)
    scales = scales * torch.tensor([6.0, 0.08, 0.08], dtype=scales.dtype)  # long on one axis, a pixel across
    quats = torch.randn(quats.shape, generator=g, dtype=quats.dtype)  # at every angle to the tile grid
    opac = torch.full_like(opac, 0.95)  # alpha reaches 1/255 far out along the needle
    compare([means, quats, scales, opac, colors], viewmat, K, size, tile_size=16)

