"""The across-view residual: the offset loses its component along the view's ray, carried by the skeleton."""

import json

import numpy as np
import pytest
import torch

from smaga.cli import run_stage
from smaga.config import compose
from smaga.errors import SmagaError
from smaga.io.subject import Poses
from smaga.nerf4d.hull import Grid
from smaga.nerf4d.model import FieldSpec, NeRF4D, load_checkpoint, render_rays, save_checkpoint
from smaga.nerf4d.stage import field_spec
from smaga.nerf4d.warp import SkeletonWarp
from tests.nerf4d.ball import distill_and_bench_warp, make_spinning_ball
from tests.nerf4d.test_warp import _poses


def _model(residual: str, seed: int = 0) -> NeRF4D:
    torch.manual_seed(seed)
    model = NeRF4D(FieldSpec([8, 16], 4, 16, 4, 4, residual=residual), np.array([-1.0, -1.0, 0.0]),
                   np.array([1.0, 1.0, 2.0]), n_times=5)
    with torch.no_grad():  # a residual that is far from zero in every direction
        model.deform.volume.normal_(0.0, 0.1)
    return model


def test_eyes_are_the_camera_centre_carried_by_each_points_blend():
    warp = SkeletonWarp(_poses(), [0, 1, 2, 3], k=3, sigma=0.03)
    # points hugging the middle bone move rigidly with it: the ray from the eye through them stays a line
    x_c = torch.tensor([[0.02, 0.0, 1.6], [0.0, 0.02, 1.62], [-0.01, 0.01, 1.58]])
    eye = torch.tensor([3.0, -2.0, 1.5])
    for v in (1, 2, 3):
        x_t = warp.forward(x_c, v)
        u = (x_t - eye) / (x_t - eye).norm(dim=-1, keepdim=True)
        ray = x_t[:, None] + torch.tensor([-0.01, 0.0, 0.01])[None, :, None] * u[:, None]  # [3, 3, 3]
        x_sk, eye_sk = warp.canonicalise(ray.reshape(1, -1, 3), torch.tensor([v]), eye[None])
        torch.testing.assert_close(x_sk, warp.canonicalise(ray.reshape(1, -1, 3), torch.tensor([v])))
        rigid = torch.linalg.inv(warp.M[v, 1].double()) @ torch.cat([eye.double(), torch.ones(1, dtype=torch.float64)])
        torch.testing.assert_close(eye_sk[0], rigid[:3].float().expand(9, 3), atol=1e-4, rtol=0)
        # the canonical samples of each ray are collinear with the carried eye
        a, b = (x_sk[0].reshape(3, 3, 3) - eye_sk[0].reshape(3, 3, 3)).unbind(1)[::2]
        assert torch.linalg.cross(a, b).norm(dim=-1).max() < 1e-4 * a.norm(dim=-1).min() * b.norm(dim=-1).min()
        # canonical points give the same eye through their canonical weights
        torch.testing.assert_close(warp.canonical_eye(x_c, v, eye), eye_sk[0, 1::3], atol=1e-4, rtol=0)


def test_across_view_offset_is_the_free_offset_without_its_ray_component():
    free, across = _model("free"), _model("across_view")
    x = torch.rand(300, 3) * torch.tensor([1.6, 1.6, 1.6]) + torch.tensor([-0.8, -0.8, 0.2])
    views = torch.randint(1, 5, (300,))
    eye = torch.randn(300, 3) * 3.0
    ray = (x - eye) / (x - eye).norm(dim=-1, keepdim=True)
    off_free, off = free.offset(x, views, eye), across.offset(x, views, eye)
    assert off_free.norm(dim=-1).median() > 0.05  # the free residual really has a ray component to lose
    assert (off * ray).sum(-1).abs().max() < 1e-6
    torch.testing.assert_close(off + (off_free * ray).sum(-1, keepdim=True) * ray, off_free, atol=1e-6, rtol=0)
    torch.testing.assert_close(free.offset(x, views), off_free)  # the free residual ignores the eye
    with pytest.raises(AssertionError, match="across-view residual needs eye_sk"):
        across.offset(x, views)


def test_rendered_offsets_are_across_the_rays():
    T = 3
    poses = Poses(["a", "b", "c"], np.array([-1, 0, 1]), np.array([[0, 0, 1.0], [0, 0, 1.4], [0, 0, 1.8]], np.float32),
                  np.zeros((T, 3, 3), np.float32), np.zeros((T, 3), np.float32))
    warp = SkeletonWarp(poses, list(range(T)), k=3, sigma=0.05)  # the identity at every frame
    model = _model("across_view")
    grid = Grid.around(np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.0]), 8)
    occ = torch.ones(grid.shape, dtype=torch.bool)
    origin = torch.tensor([0.0, -4.0, 1.0])
    dirs = torch.stack([torch.rand(32) * 0.3 - 0.15, torch.ones(32), torch.rand(32) * 0.3 - 0.15], -1)
    out = render_rays(model, warp, grid, occ, origin.expand(1, 32, 3), dirs[None], torch.full((1, 32), 3.2),
                      torch.full((1, 32), 4.8), torch.tensor([2]), samples=8, with_colour=False)
    ray = out["x_sk"] - origin
    ray = ray / ray.norm(dim=-1, keepdim=True)
    assert out["offset"].norm(dim=-1).median() > 0.02  # the offsets are there, only across the rays
    assert (out["offset"] * ray).sum(-1).abs().max() < 1e-5


def test_checkpoint_keeps_the_residual_and_bad_names_are_one_line_errors(tmp_path):
    grid = Grid(lo=np.zeros(3), voxel=0.1, shape=(2, 2, 2))
    save_checkpoint(tmp_path / "c.pt", _model("across_view"), grid, torch.ones(2, 2, 2, dtype=torch.bool), {})
    assert load_checkpoint(tmp_path / "c.pt")[0].needs_eye
    assert field_spec(compose([])).residual == "free"
    with pytest.raises(SmagaError, match="nerf4d.residual='along': not one of free, across_view"):
        field_spec(compose(["nerf4d.residual=along"]))


def test_across_view_residual_end_to_end_with_hull_refinement(tmp_path, capsys):
    """Training, hull refinement (nerf4d.hull_prune_at: the hull shrinks and the ball still renders through it),
    the depth maps, the carving and `smaga bench warp` all go through the across-view residual."""
    subject = make_spinning_ball(tmp_path)
    cfg = compose([f"paths.root={tmp_path}", "subject.name=ball", "profile=tiny", "nerf4d.residual=across_view",
                   "nerf4d.w_deform=0.1", "nerf4d.hull_prune_at=[0.5]", "nerf4d.hull_prune_opacity=0.05"])
    run_stage("nerf4d", cfg)
    m = json.loads((tmp_path / "models" / "nerf4d" / "ball" / "metrics.json").read_text())
    steps = m["hull_refinements"]  # the refinement after half of the tiny profile's 120 iterations shrinks the hull
    assert [s["iteration"] for s in steps] == [0.0, 60.0] and steps[1]["voxels"] < steps[0]["voxels"]
    assert m["hull_voxels"] == steps[1]["voxels"] and m["silhouette_iou_mean"] > 0.8
    res = distill_and_bench_warp(tmp_path, subject, cfg, capsys, iterations=100)
    # the ground-truth ball translates while its poses say it spins: the skeleton leaves the spin (a turn of
    # the ball, tens of cm), and even the tiny profile's coarse residual fitted to it removes a good part
    for part in res.values():
        assert part["skeleton"]["median_cm"] > 10 and part["fitted"]["median_cm"] < 0.8 * part["skeleton"]["median_cm"]
