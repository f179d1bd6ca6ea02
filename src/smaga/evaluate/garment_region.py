"""The garment's image region of a synthetic frame: the pixels where the ground-truth garment is visible.

Secondary motion lives on the garment, a few percent of the pixels; PSNR over the whole frame dilutes it
(on skirt_long's test_pose, default profile, the visible garment covers 2.1 % of the pixels and carries 61 %
(SMAD) and 67 % (LBS) of the squared error, docs/evaluation.md). `psnr_garment` scores those pixels alone. Visibility comes from the
benchmark's own mesh rasterizer (z-buffer of body + garment at the camera's resolution), so body parts in
front of the garment (an arm across a skirt) are not counted.
"""

from __future__ import annotations

import numpy as np

from smaga.errors import SmagaError
from smaga.io.subject import Camera, PreparedSubject
from smaga.synth.raster import rasterize


class GarmentRegions:
    """Visible-garment masks [H, W] bool per (camera, frame), from [T, V, 3] body and garment vertices."""

    def __init__(self, cameras: dict[str, Camera], body_v: np.ndarray, body_f: np.ndarray, garment_v: np.ndarray,
                 garment_f: np.ndarray) -> None:
        self.cameras, self.body_v, self.garment_v = cameras, body_v, garment_v
        body_f, garment_f = np.asarray(body_f, np.int64), np.asarray(garment_f, np.int64)
        self.n_body_faces, self.n_garment_faces = len(body_f), len(garment_f)
        self.faces = np.concatenate([body_f, garment_f + body_v.shape[1]])

    @classmethod
    def of(cls, subject: PreparedSubject) -> "GarmentRegions":
        return cls(subject.cameras(), subject.gt("body_vertices"), subject.gt("body_faces"),
                   subject.gt("garment_vertices"), subject.gt("garment_faces"))

    def mask(self, cam: str, t: int) -> np.ndarray:
        c = self.cameras[cam]
        if self.n_garment_faces == 0:  # a subject without a garment mesh (the test ball): no garment pixel
            return np.zeros((c.height, c.width), bool)
        if not 0 <= t < len(self.garment_v):
            raise SmagaError(f"gt/garment_vertices: frame {t} beyond the ground truth ({len(self.garment_v)} frames)")
        vertices = np.concatenate([self.body_v[t], self.garment_v[t]])
        return rasterize(vertices, self.faces, c).face_id >= self.n_body_faces
