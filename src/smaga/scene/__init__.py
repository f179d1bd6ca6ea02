"""The ground-truth scene renderer: triangle meshes with a z-buffer, textures, and the clothed person of a
synthetic timeline (body + garment). Shared by the benchmark's frames (`smaga synth`), PGI's depth error
(`smaga distill`) and the evaluation's garment region (`smaga evaluate`); see scene/raster.py for why the truth
is not rendered with the project's Gaussian renderer. Numpy only: importing it never imports torch.
"""

from smaga.scene.clothed import ClothedScene
from smaga.scene.raster import (
    DEFAULT_COLOR,
    Fragments,
    Mesh,
    concat_meshes,
    rasterize,
    render_mesh,
    render_meshes,
    vertex_normals,
)
from smaga.scene.texture import KINDS, Layered, Texture, linear_to_srgb, srgb_to_linear

__all__ = [
    "DEFAULT_COLOR",
    "KINDS",
    "ClothedScene",
    "Fragments",
    "Layered",
    "Mesh",
    "Texture",
    "concat_meshes",
    "linear_to_srgb",
    "rasterize",
    "render_mesh",
    "render_meshes",
    "srgb_to_linear",
    "vertex_normals",
]
