"""A camera that crops to the subject (intrinsics per frame, `Camera.K_frames`) is read at each frame by every
stage that projects: the 4D NeRF's rays, SMAD's and the LBS baseline's camera tensors and renders, and
evaluate's garment region. The oracle is the camera at that frame, `Camera.at(t)`, used on its own."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import torch

from smaga.evaluate.garment_region import GarmentRegions
from smaga.io.subject import Camera, PreparedSubject
from smaga.lbs.data import camera
from smaga.nerf4d import load_views, pixel_dirs
from smaga.render import RenderConfig, render
from smaga.smad import NodeGaussians, camera_tensors, render_frames
from tests.helpers import zooming


def test_the_4d_nerf_casts_each_frame_s_rays(follow_ball_subject):
    s = PreparedSubject(follow_ball_subject)
    frames = s.splits()["train"].frames
    views = load_views(s, SimpleNamespace(frames=frames), ["cam00"])
    cam = s.cameras()["cam00"]
    for v, t in enumerate(frames):
        o, d = pixel_dirs(cam.at(t))
        torch.testing.assert_close(views.dirs[v], d)
        torch.testing.assert_close(views.origins[v], o)
        np.testing.assert_array_equal(views.cams[v].K, cam.K_frames[t])
    assert not torch.allclose(views.dirs[0], views.dirs[-1])  # the zoom changes the rays


def _ball_gaussians(centre: tuple[float, float, float]) -> NodeGaussians:
    g = torch.Generator().manual_seed(0)
    means = torch.tensor(centre) + 0.2 * torch.randn(40, 3, generator=g)
    return NodeGaussians(means, torch.tensor([[1.0, 0, 0, 0]]).repeat(40, 1), torch.full((40, 3), 0.05),
                         torch.full((40,), 0.8), torch.rand(40, 3, generator=g))


def test_smad_renders_each_frame_with_its_intrinsics(follow_ball_subject):
    s = PreparedSubject(follow_ball_subject)
    cams, frames = s.cameras(), s.splits()["train"].frames[:4]
    vm, K, w, h = camera_tensors(cams, ["cam00"], frames, "cpu")
    assert vm.shape == (1, 4, 4) and K.shape == (4, 1, 3, 3)
    gs = [_ball_gaussians((0.0, 0.0, 1.0)) for _ in frames]
    images = render_frames(gs, vm, K, w, h, RenderConfig())
    for k, (g, t) in enumerate(zip(gs, frames)):
        at = cams["cam00"].at(t)
        alone = render(g.means, g.quats, g.scales, g.opacities, g.colours, vm,
                       torch.tensor(at.K, dtype=torch.float32)[None], w, h, config=RenderConfig()).image
        torch.testing.assert_close(images[k], alone)
    assert not torch.allclose(images[0], images[-1])  # same Gaussians, another zoom


def test_the_lbs_baseline_reads_each_frame_s_intrinsics(follow_ball_subject):
    s = PreparedSubject(follow_ball_subject)
    frames = s.splits()["train"].frames
    tensors = camera(s, "cam00", frames)
    assert tensors.K.shape == (len(frames), 3, 3)
    for k, t in enumerate(frames):
        np.testing.assert_allclose(tensors.K[k].numpy(), s.cameras()["cam00"].at(t).K, rtol=1e-6)


def test_the_garment_region_is_seen_by_the_camera_at_its_frame():
    quad = np.array([[-0.3, -0.2, 3.0], [0.4, -0.2, 3.0], [0.4, 0.3, 3.0], [-0.3, 0.3, 3.0]])
    faces = np.array([[0, 1, 2], [0, 2, 3]], np.int64)
    fixed = Camera(K=np.array([[20.0, 0, 20], [0, 20.0, 20], [0, 0, 1]]), w2c=np.eye(4), width=40, height=40)
    cam = zooming(fixed, np.array([[0.0, 0.0, 3.0], [0.05, 0.05, 3.0], [0.1, 0.0, 3.0]]))
    verts = np.repeat(quad[None], 3, axis=0)
    regions = GarmentRegions({"c": cam}, verts[:, :0], np.zeros((0, 3), np.int64), verts, faces)
    for t in range(3):
        alone = GarmentRegions({"c": cam.at(t)}, verts[:, :0], np.zeros((0, 3), np.int64), verts, faces)
        assert np.array_equal(regions.mask("c", t), alone.mask("c", t))
    assert regions.mask("c", 2).sum() > regions.mask("c", 0).sum()  # zoomed in: the quad covers more pixels
