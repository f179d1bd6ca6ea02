"""Differentiable 3D Gaussian splatting (gsplat "classic" conventions); see docs/render.md.

    from smaga.render import render, RenderConfig
    out = render(means, quats, scales, opacities, colors, viewmats, Ks, width, height)
    out.image, out.alpha, out.depth

Backends: a C++ CPU rasterizer (JIT-built on first use, never at import), a pure-torch oracle, and
gsplat on CUDA. Modules with a leading underscore are internal.
"""

from smaga.render._render import RenderOutput, render
from smaga.render.config import RenderConfig

__all__ = ["RenderConfig", "RenderOutput", "render"]
