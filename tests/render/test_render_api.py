"""Public API contract: lazy loading, config fields, backend selection, determinism, shapes."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import pytest
import torch

from smaga.errors import SmagaError
from smaga.render import RenderConfig, RenderOutput, render
from smaga.render import _backend

from .conftest import random_scene


def test_import_compiles_nothing():
    code = (
        "import sys, smaga, smaga.render\n"
        "from smaga.render import _backend\n"
        "assert _backend.load_cpp.cache_info().currsize == 0\n"
        "assert 'torch.utils.cpp_extension' not in sys.modules\n"
        "assert not any(m.startswith('smaga_render_cpu') for m in sys.modules)\n"
        "import smaga as s; assert 'torch' not in dir(s)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_output_shapes_single_and_multi_camera(cpp_ext):
    params, viewmat, K, size = random_scene(200, 24, seed=0)
    one = render(*params, viewmat, K, size, size + 4)
    assert isinstance(one, RenderOutput) and one.backend == "cpp"
    assert one.image.shape == (size + 4, size, 3) and one.alpha.shape == (size + 4, size, 1)
    assert one.depth.shape == (size + 4, size, 1) and one.radii.shape == (200, 2)
    many = render(*params, viewmat.expand(3, 4, 4), K.expand(3, 3, 3), size, size + 4)
    assert many.image.shape == (3, size + 4, size, 3)
    with pytest.raises(AssertionError, match=r"\(200, 4\)|torch.Size\(\[200, 3\]\)"):
        render(params[0], params[2], params[2], params[3], params[4], viewmat, K, size, size)


def test_sh_colours_and_background(cpp_ext):
    params, viewmat, K, size = random_scene(300, 24, seed=1)
    sh = torch.zeros(300, 16, 3)
    sh[:, 0] = (params[4] - 0.5) / 0.2820947917738781  # degree-0 SH that reproduces the plain colours
    a = render(*params[:4], sh, viewmat, K, size, size, sh_degree=3)
    b = render(*params, viewmat, K, size, size)
    torch.testing.assert_close(a.image, b.image, rtol=1e-5, atol=1e-5)
    white = render(*params, viewmat, K, size, size, torch.ones(3))
    torch.testing.assert_close(white.image, b.image + (1 - b.alpha), rtol=1e-5, atol=1e-5)


def test_every_config_field_is_used(cpp_ext, monkeypatch):
    params, viewmat, K, size = random_scene(800, 32, seed=2)
    params[3][:100] = 0.9999  # above both alpha caps (classic 0.999, inria 0.99)
    base = render(*params, viewmat, K, size, size, config=RenderConfig())
    # tile_size barely changes pixels (alpha < 1/255 outside 3.33 sigma), so check it reaches the binning
    from smaga.render import _wrapper

    seen = []
    real = _wrapper.bin_tiles_cpp
    monkeypatch.setattr(_wrapper, "bin_tiles_cpp", lambda *a: seen.append(a[-1]) or real(*a))
    render(*params, viewmat, K, size, size, config=RenderConfig(tile_size=16))
    assert seen == [16]
    changed = {
        "mode": "inria", "eps2d": 1.0, "near_plane": 3.0, "far_plane": 3.0 + 1e-3,
    }  # fmt: skip
    fields = {f.name for f in dataclasses.fields(RenderConfig)}
    assert fields == set(changed) | {"backend", "tile_size"}, "a new RenderConfig field needs a line here"
    for name, value in changed.items():
        kw = {name: value} if name != "far_plane" else {"near_plane": 0.01, "far_plane": value}
        out = render(*params, viewmat, K, size, size, config=RenderConfig(**kw))
        assert not torch.equal(out.image, base.image), f"render.{name} changes nothing"
    assert render(*params, viewmat, K, size, size, config=RenderConfig(backend="torch")).backend == "torch"


@pytest.mark.parametrize("bad", [{"backend": "vulkan"}, {"mode": "fast"}, {"tile_size": 0}, {"near_plane": -1.0}])
def test_bad_config_raises(bad):
    params, viewmat, K, size = random_scene(10, 8, seed=0)
    with pytest.raises(SmagaError, match=next(iter(bad))):
        render(*params, viewmat, K, size, size, config=RenderConfig(**bad))


def test_unavailable_backends_raise():
    params, viewmat, K, size = random_scene(10, 8, seed=0)
    with pytest.raises(SmagaError, match="gsplat"):
        render(*params, viewmat, K, size, size, config=RenderConfig(backend="gsplat"))
    meta = [p.to("meta") for p in params]
    with pytest.raises(SmagaError, match="CPU"):
        render(*meta, viewmat.to("meta"), K.to("meta"), size, size, config=RenderConfig(backend="cpp"))


def test_failed_build_warns_and_falls_back(monkeypatch):
    def broken():
        raise _backend.BackendError("csrc: building the C++ rasterizer failed: no compiler")

    monkeypatch.setattr(_backend, "load_cpp", broken)
    _backend.cpp_or_none.cache_clear()
    try:
        params, viewmat, K, size = random_scene(50, 16, seed=0)
        with pytest.warns(RuntimeWarning, match="falling back to the slow pure-torch"):
            out = render(*params, viewmat, K, size, size)
        assert out.backend == "torch"
    finally:
        _backend.cpp_or_none.cache_clear()


def test_deterministic_across_thread_counts(cpp_ext):
    params, viewmat, K, size = random_scene(3000, 64, seed=6)
    results = []
    before = torch.get_num_threads()
    try:
        for threads in (1, 2, 1):
            torch.set_num_threads(threads)
            leaves = [p.clone().requires_grad_() for p in params]
            out = render(*leaves, viewmat, K, size, size)
            grads = torch.autograd.grad(out.image.square().sum() + out.depth.sum(), leaves)
            results.append((out.image, *grads))
    finally:
        torch.set_num_threads(before)
    for other in results[1:]:
        assert all(torch.equal(a, b) for a, b in zip(results[0], other))
