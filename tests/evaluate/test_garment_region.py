"""The garment region: visible garment pixels by z-buffer, against a hand-computed projection."""

from __future__ import annotations

import numpy as np
import pytest

from smaga.errors import SmagaError
from smaga.evaluate.garment_region import GarmentRegions
from smaga.io.subject import Camera


def _quad(x0: float, x1: float, y0: float, y1: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]], np.float64)
    return v, np.array([[0, 1, 2], [0, 2, 3]], np.int64)


def _camera(size: int = 40, f: float = 40.0) -> Camera:
    K = np.array([[f, 0, size / 2], [0, f, size / 2], [0, 0, 1.0]])
    return Camera(K=K, w2c=np.eye(4), width=size, height=size)


def _pixels(x0, x1, y0, y1, z, cam: Camera) -> np.ndarray:
    """Pixel centres (u + 0.5, v + 0.5) whose ray meets the axis-aligned quad (closed form of the projection)."""
    u = (np.arange(cam.width) + 0.5 - cam.K[0, 2]) * z / cam.K[0, 0]
    v = (np.arange(cam.height) + 0.5 - cam.K[1, 2]) * z / cam.K[1, 1]
    return ((v[:, None] > y0) & (v[:, None] < y1)) & ((u[None] > x0) & (u[None] < x1))


def test_visible_garment_pixels_exclude_the_body_in_front():
    cam = _camera()
    body_v, body_f = _quad(-0.5, 0.05, -0.5, 0.5, 2.0)  # the body's left part, nearer than the garment
    garment_v, garment_f = _quad(-0.3, 0.4, -0.2, 0.3, 3.0)
    regions = GarmentRegions({"c": cam}, body_v[None], body_f, garment_v[None], garment_f)
    got = regions.mask("c", 0)
    expected = _pixels(-0.3, 0.4, -0.2, 0.3, 3.0, cam) & ~_pixels(-0.5, 0.05, -0.5, 0.5, 2.0, cam)
    assert got.any() and np.array_equal(got, expected)
    # moved in front of the body, the whole garment quad is visible
    regions = GarmentRegions({"c": cam}, body_v[None], body_f, (garment_v - [0, 0, 1.5])[None], garment_f)
    assert np.array_equal(regions.mask("c", 0), _pixels(-0.3, 0.4, -0.2, 0.3, 1.5, cam))


def test_no_garment_mesh_gives_an_empty_region():
    cam = _camera()
    body_v, body_f = _quad(-0.5, 0.5, -0.5, 0.5, 2.0)
    regions = GarmentRegions({"c": cam}, body_v[None], body_f, np.zeros((1, 0, 3)), np.zeros((0, 3), np.int64))
    assert not regions.mask("c", 0).any()


def test_a_frame_beyond_the_ground_truth_names_the_file():
    cam = _camera()
    body_v, body_f = _quad(-0.5, 0.05, -0.5, 0.5, 2.0)
    garment_v, garment_f = _quad(-0.3, 0.4, -0.2, 0.3, 3.0)
    regions = GarmentRegions({"c": cam}, body_v[None], body_f, garment_v[None], garment_f)
    with pytest.raises(SmagaError, match=r"gt/body_vertices: frame 1 beyond the ground truth \(1 frames\)"):
        regions.mask("c", 1)
