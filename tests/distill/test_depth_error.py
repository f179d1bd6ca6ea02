"""The NeRF-vs-ground-truth depth error on a closed-form scene: one camera, a square of known depth."""

import numpy as np
import pytest
import torch

from smaga.distill.depth import RayDepths
from smaga.distill.depth_error import depth_metrics, signed_depth_errors
from smaga.errors import SmagaError
from smaga.io.subject import Camera
from smaga.nerf4d import Views, pixel_dirs
from smaga.scene import ClothedScene

SIZE, Z = 8, 2.0  # pixels; the ground-truth square's camera depth (metres)


def _quad(half: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[-half, -half, z], [half, -half, z], [half, half, z], [-half, half, z]], np.float64)
    return v, np.array([[0, 1, 2], [0, 2, 3]], np.int64)


def _rays(depth: torch.Tensor, time: int = 0) -> RayDepths:
    cam = Camera(K=np.array([[10.0, 0, SIZE / 2], [0, 10.0, SIZE / 2], [0, 0, 1]]), w2c=np.eye(4), width=SIZE,
                 height=SIZE)
    o, d = pixel_dirs(cam)
    views = Views([cam], torch.tensor([time]), torch.zeros(1, SIZE, SIZE, 3), torch.ones(1, SIZE, SIZE), o[None], d[None])
    n = SIZE * SIZE
    return RayDepths(points=np.zeros((0, 3), np.float32), depth=depth.reshape(1, n), front=depth.reshape(1, n),
                     near=torch.zeros(1, n), far=torch.full((1, n), 4.0), views=views, warp=None)  # type: ignore[arg-type]


def test_errors_are_signed_camera_depths_against_the_visible_surface():
    body_v, body_f = _quad(10.0, Z)  # fills the image: every pixel sees it
    garment_v, garment_f = _quad(0.15, Z - 0.5)  # in front of the body, covering the centre pixels
    depth = torch.full((SIZE, SIZE), Z - 0.05)  # the NeRF stops 5 cm in front of the body
    depth[0, 0] = float("inf")  # a ray that never terminated is not scored
    errors, garment = signed_depth_errors(_rays(depth), [0], ClothedScene(body_v[None], body_f, garment_v[None], garment_f))
    assert errors.size == SIZE * SIZE - 1
    # the garment square spans |x| < 0.15 at 1.5 m: pixel centres within 0.15 * 10 / 1.5 = 1 px of the centre
    assert garment.sum() == 4
    np.testing.assert_allclose(errors[~garment], -0.05, atol=1e-6)
    np.testing.assert_allclose(errors[garment], 0.45, atol=1e-6)  # behind the nearer garment
    m = depth_metrics(errors, garment, 0.03)
    assert m["depth_rays"] == 63 and m["depth_within"] == 0.0
    assert m["depth_in_front"] == pytest.approx(59 / 63)
    assert m["depth_median_error"] == pytest.approx(0.05) and m["depth_within_garment"] == 0.0
    assert depth_metrics(errors, garment, 0.06)["depth_within"] == pytest.approx(59 / 63)


def test_the_view_time_picks_the_ground_truth_frame():
    body_v = np.stack([_quad(10.0, Z)[0], _quad(10.0, Z + 1.0)[0]])  # the body steps back 1 m at frame 1
    faces = _quad(10.0, Z)[1]
    depth = torch.full((SIZE, SIZE), Z + 1.0)
    empty_v, empty_f = np.zeros((2, 0, 3)), np.zeros((0, 3), np.int64)
    errors, _ = signed_depth_errors(_rays(depth, time=0), [1, 0], ClothedScene(body_v, faces, empty_v, empty_f))
    np.testing.assert_allclose(errors, 0.0, atol=1e-6)  # time 0 is global frame 1 through `frames`
    with pytest.raises(SmagaError, match=r"gt/body_vertices: frame 5 beyond the ground truth \(2 frames\)"):
        signed_depth_errors(_rays(depth, time=0), [5], ClothedScene(body_v, faces, empty_v, empty_f))
