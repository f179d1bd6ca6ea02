"""The ground-truth clothed person of a synthetic timeline (body + garment meshes), rasterised per frame.

One z-buffer for whoever needs to know what a camera sees of the truth: the evaluation's garment region
(`smaga.evaluate.garment_region`) and PGI's depth error (`smaga.distill.depth_error`). Same rasteriser as the
benchmark's frames, so the visible surface is the one the images show.
"""

from __future__ import annotations

import numpy as np

from smaga.errors import SmagaError
from smaga.io.subject import Camera, PreparedSubject
from smaga.scene.raster import Fragments, rasterize


class ClothedScene:
    """Body and garment vertices [T, V, 3] with their faces; faces >= n_body_faces are the garment's."""

    def __init__(self, body_v: np.ndarray, body_f: np.ndarray, garment_v: np.ndarray, garment_f: np.ndarray) -> None:
        self.body_v, self.garment_v = body_v, garment_v
        body_f, garment_f = np.asarray(body_f, np.int64), np.asarray(garment_f, np.int64)
        self.n_body_faces, self.n_garment_faces = len(body_f), len(garment_f)
        self.faces = np.concatenate([body_f, garment_f + body_v.shape[1]])

    @classmethod
    def of(cls, subject: PreparedSubject) -> "ClothedScene":
        return cls(subject.gt("body_vertices"), subject.gt("body_faces"), subject.gt("garment_vertices"),
                   subject.gt("garment_faces"))

    def fragments(self, camera: Camera, t: int) -> Fragments:
        """The z-buffer of frame t seen by `camera` (face ids index body faces, then garment faces)."""
        if not 0 <= t < len(self.body_v):
            raise SmagaError(f"gt/body_vertices: frame {t} beyond the ground truth ({len(self.body_v)} frames)")
        return rasterize(np.concatenate([self.body_v[t], self.garment_v[t]]), self.faces, camera)
