"""The benchmark's frames: the body and garment meshes with their prints, through the mesh rasterizer."""

from __future__ import annotations

import numpy as np

from smaga.body import BodyModel
from smaga.io.subject import Camera
from smaga.scene import Layered, Mesh, Texture, render_meshes
from smaga.synth.garment import Garment

# Prints at two scales each, so that motion shows in the pixels (every feature is >= 4 px at the default
# resolution on the framed subject: docs/prepared_subject.md). The garment: checker squares of 1/12 of its length and
# bands of 1/4 of it. The body, a printed suit in the rest pose's (x, z) plane: bands 7 cm tall, stripes 15 cm wide.
GARMENT_TEXTURE = Layered(
    Texture("checker", color_a=(0.80, 0.20, 0.15), color_b=(0.95, 0.85, 0.55), frequency=6.0),
    Texture("stripes", color_a=(0.15, 0.10, 0.30), color_b=(1.0, 1.0, 1.0), frequency=2.0, angle_deg=90.0),
    weight=0.3)
BODY_TEXTURE = Layered(
    Texture("stripes", color_a=(0.15, 0.20, 0.45), color_b=(0.75, 0.80, 0.90), frequency=7.0, angle_deg=90.0),
    Texture("stripes", color_a=(0.90, 0.55, 0.20), color_b=(0.20, 0.20, 0.20), frequency=3.3),
    weight=0.35)


def body_uv(rest_vertices: np.ndarray) -> np.ndarray:
    """[V, 2] texture coordinates of the body's print: the rest pose's (x, z) in metres (a planar projection,
    so the print has no seam)."""
    return np.asarray(rest_vertices, np.float64)[:, [0, 2]]


def render_frame(body: BodyModel, uv: np.ndarray, garment: Garment, body_v: np.ndarray, garment_v: np.ndarray,
                 cam: Camera, ssaa: int) -> tuple[np.ndarray, np.ndarray]:
    """One frame's image and mask; `uv` is `body_uv(body.rest_vertices)`, made once per subject."""
    meshes = [Mesh(body_v, body.faces, uv=uv, material=1),
              Mesh(garment_v, garment.faces, uv=garment.uv, material=0)]
    return render_meshes(meshes, cam, materials=[GARMENT_TEXTURE, BODY_TEXTURE], ssaa=ssaa)
