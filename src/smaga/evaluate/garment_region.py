"""The garment's image region of a synthetic frame: the pixels where the ground-truth garment is visible.

Secondary motion lives on the garment, a few percent of the pixels; PSNR over the whole frame dilutes it
(on skirt_long's test_pose, default profile, the visible garment covers 2.1 % of the pixels and carries 61 %
(SMAD) and 67 % (LBS) of the squared error, docs/evaluation.md). `psnr_garment` scores those pixels alone.
Visibility comes from the benchmark's own mesh rasterizer (`smaga.scene.ClothedScene`: z-buffer of body + garment
at the camera's resolution), so body parts in front of the garment (an arm across a skirt) are not counted.
"""

from __future__ import annotations

import numpy as np

from smaga.io.subject import Camera, PreparedSubject
from smaga.scene import ClothedScene


class GarmentRegions:
    """Visible-garment masks [H, W] bool per (camera, frame), from [T, V, 3] body and garment vertices."""

    def __init__(self, cameras: dict[str, Camera], body_v: np.ndarray, body_f: np.ndarray, garment_v: np.ndarray,
                 garment_f: np.ndarray) -> None:
        self.cameras, self.scene = cameras, ClothedScene(body_v, body_f, garment_v, garment_f)
        self.n_garment_faces = self.scene.n_garment_faces

    @classmethod
    def of(cls, subject: PreparedSubject) -> "GarmentRegions":
        return cls(subject.cameras(), subject.gt("body_vertices"), subject.gt("body_faces"),
                   subject.gt("garment_vertices"), subject.gt("garment_faces"))

    def mask(self, cam: str, t: int) -> np.ndarray:
        c = self.cameras[cam]
        if self.n_garment_faces == 0:  # a subject without a garment mesh (the test ball): no garment pixel
            return np.zeros((c.height, c.width), bool)
        return self.scene.fragments(c.at(t), t).face_id >= self.scene.n_body_faces
