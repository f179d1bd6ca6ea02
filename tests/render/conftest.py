"""Shared fixtures of the renderer tests: the C++ extension is built (or loaded from cache) once."""

from __future__ import annotations

import pytest
import torch

from smaga.bench.scenes import avatar_scene, front_camera


@pytest.fixture(scope="package")
def cpp_ext():
    """The compiled extension; a build failure fails the tests that need it (it is never skipped)."""
    from smaga.render._backend import load_cpp

    return load_cpp()


def edge_scene(dtype: torch.dtype = torch.float32, seed: int = 1):
    """Gaussians behind the camera, off screen, huge, tiny, opacity ~0 and ~1, and a deep stack that ends
    pixels by early stop; plus a body-like crowd. Returns (params list, viewmat, K, size)."""
    g = torch.Generator().manual_seed(seed)
    size = 32
    viewmat, K = front_camera(size, dtype=torch.float64)
    n = 120
    means = torch.randn(n, 3, generator=g, dtype=torch.float64) * torch.tensor([0.25, 0.15, 0.5]) + torch.tensor(
        [0.0, 0.0, 0.85]
    )
    scales = 0.04 * torch.exp(0.3 * torch.randn(n, 3, generator=g, dtype=torch.float64))
    opac = 0.2 + 0.7 * torch.rand(n, generator=g, dtype=torch.float64)
    means[0:4, 1] = -3.5  # behind the camera (camera at y = -3, looking +y)
    means[4:8, 0] = 5.0  # far off screen
    scales[8:10] = 1.5  # huge: covers the image
    opac[8:10] = 0.05
    scales[10:14] = 1e-4  # tiny: sub-pixel, only the 0.3 px^2 filter keeps it visible
    opac[14:18] = 1e-3  # below 1/255 everywhere: never composited
    opac[18:24] = 0.9999  # clamped at alpha_max
    means[24:60] = torch.tensor([0.02, -0.2, 0.9]) + 0.01 * torch.randn(36, 3, generator=g, dtype=torch.float64)
    opac[24:60] = 0.95  # a deep stack: transmittance falls below 1e-4 -> early stop
    quats = torch.randn(n, 4, generator=g, dtype=torch.float64)
    colors = torch.rand(n, 3, generator=g, dtype=torch.float64)
    params = [t.to(dtype) for t in (means, quats, scales, opac, colors)]
    return params, viewmat.to(dtype), K.to(dtype), size


def random_scene(n: int, size: int, seed: int, dtype: torch.dtype = torch.float32):
    sc = avatar_scene(n, size, seed=seed, dtype=dtype)
    return sc.params(), sc.viewmat, sc.K, size
