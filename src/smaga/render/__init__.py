"""Differentiable 3D Gaussian splatting (gsplat "classic" conventions); see docs/render.md.

    from smaga.render import render, RenderConfig
    out = render(means, quats, scales, opacities, colors, viewmats, Ks, width, height)
    out.image, out.alpha, out.depth

Backends: a C++ CPU rasterizer (JIT-built on first use, never at import), a pure-torch oracle, and
gsplat on CUDA; the same extension holds the candidate loop of `smaga.scene`'s mesh z-buffer. Modules with
a leading underscore are internal. `render` and `RenderOutput` are imported
on first access, so `smaga.config` can read `RenderConfig` without importing torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports
from smaga.render.config import RenderConfig

if TYPE_CHECKING:
    from smaga.render._backend import cpp_or_none
    from smaga.render._render import RenderOutput, render

__all__, __getattr__ = lazy_exports(__name__, {
    "_render": ("RenderOutput", "render"),
    "_backend": ("cpp_or_none",),  # the C++ extension (or None, warned once); smaga.scene's z-buffer uses it
})
__all__ = ["RenderConfig", *__all__]
