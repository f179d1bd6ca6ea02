"""End to end on the spinning ball: `smaga nerf4d` then `smaga distill` at the tiny profile."""

import json
import math

import numpy as np
import pytest
import torch

from smaga.config import compose
from smaga.distill import warp_of
from smaga.distill.silhouette import silhouette_consistent
from smaga.errors import SmagaError
from smaga.io.ply import read_ply
from smaga.io.subject import PreparedSubject
from smaga.nerf4d import heading_weights, load_checkpoint, load_views, view_headings
from smaga.nerf4d.hull import project
from smaga.stages import run_stage
from tests.helpers.spinning_ball import RADIUS, ball_centre, make_spinning_ball


@pytest.fixture(scope="module")
def pgi_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("pgi")
    subject = make_spinning_ball(root)
    cfg = compose([f"paths.root={root}", "subject.name=ball", "profile=tiny"])
    run_stage("nerf4d", cfg)
    run_stage("distill", cfg)
    return root, subject, cfg


def test_nerf4d_outputs(pgi_run):
    root, _, cfg = pgi_run
    out, report = root / "models" / "nerf4d" / "ball", root / "reports" / "stages" / "nerf4d" / "ball"
    assert [p.name for p in out.iterdir()] == ["checkpoint.pt"]
    assert (report / "dvclive" / "metrics.json").is_file()
    metrics = json.loads((report / "summary.json").read_text())
    assert metrics["iou_frames"] == len(range(0, 16, cfg.nerf4d.iou_stride))  # every k-th of 16 training views
    assert metrics["silhouette_iou_mean"] > 0.8


def test_distilled_centres_lie_on_the_ball(pgi_run):
    root, subject, cfg = pgi_run
    g = read_ply(root / "data" / "canonical" / "ball" / "gaussians.ply")
    assert 50 <= len(g.means) <= cfg.distill.n_gaussians
    r = np.linalg.norm(g.means - ball_centre(subject), axis=1)
    # pixels are ~5 cm at the ball and the tiny run is short: most centres must sit on a shell at the
    # radius rather than fill the ball (a solid ball would put half of them deeper than 0.05 m)
    assert np.median(np.abs(r - RADIUS)) < 0.05
    assert np.mean(np.abs(r - RADIUS) < 0.1) > 0.75
    assert np.allclose(np.exp(g.log_scales[:, 0]), np.exp(g.log_scales[:, 2]))  # isotropic


def test_template_and_metrics(pgi_run):
    root, subject, cfg = pgi_run
    out = root / "data" / "canonical" / "ball"
    t = read_ply(out / "template.ply")
    assert len(t.means) == cfg.distill.template_gaussians  # sampled on the template: the ball points' hull
    r = np.linalg.norm(t.means - ball_centre(subject), axis=1)
    assert r.max() <= RADIUS + 1e-6 and np.median(r) > RADIUS - 0.03  # on the hull, inside the sphere
    m = json.loads((out / "pgi_metrics.json").read_text())
    for key in ("coverage_gaussians", "coverage_template", "precision_gaussians", "precision_template",
                "silhouette_iou"):
        assert 0.0 <= m[key] <= 1.0, key
    assert m["ground_truth"] is True
    assert m["coverage_gaussians"] > 0.5  # (the ball's ground truth is a sparse point cloud: precision is low)
    # the ball has no faces to rasterise, so no ray has a ground-truth depth: counted as none, not as zeros
    assert m["depth_rays"] == 0 and all(math.isnan(m[k]) for k in ("depth_within", "depth_median_error"))


def test_distill_without_nerf4d_names_the_checkpoint(tmp_path):
    make_spinning_ball(tmp_path, size=24, frames_per_seq=3)
    cfg = compose([f"paths.root={tmp_path}", "subject.name=ball", "profile=tiny"])
    with pytest.raises(SmagaError, match="checkpoint.pt: 4D NeRF checkpoint not found"):
        run_stage("distill", cfg)
    assert not (tmp_path / "data" / "canonical").exists()


@pytest.mark.parametrize("override, key", [("distill.carve_quantile=0.7", "carve_quantile"),
                                           ("distill.carve_quantile=0", "carve_quantile"),
                                           ("distill.carve_fraction=1.5", "carve_fraction"),
                                           ("distill.hidden_fraction=1.5", "hidden_fraction"),
                                           ("distill.silhouette_balance=-1", "silhouette_balance"),
                                           ("distill.silhouette_bins=0", "silhouette_bins")])
def test_a_bad_carving_share_fails_at_composition(override, key):
    # smaga.config.validate runs DistillConfig.check: a bad share never reaches a stage
    with pytest.raises(SmagaError, match=f"distill.{key}: "):
        compose(["profile=tiny", override])


def test_silhouette_test_keeps_the_ball_and_drops_points_beside_it(pgi_run):
    root, subject, _ = pgi_run
    _, _, _, meta = load_checkpoint(root / "models" / "nerf4d" / "ball" / "checkpoint.pt")
    warp = warp_of(PreparedSubject(subject), meta)
    views = load_views(PreparedSubject(subject), warp, list(meta["cameras"]))
    pixel = 2 * 3.0 * math.tan(math.radians(20)) / 40  # metres per pixel at the ball (conftest's cameras)
    dirs = np.array([[1.0, 0, 0], [0, 1.0, 0], [-0.6, 0.8, 0], [0, 0, 1.0], [0, 0, -1.0]])
    radii = np.array([0.0, RADIUS - 1.5 * pixel, RADIUS + 2.5 * pixel, 2 * RADIUS])
    x = ball_centre(subject) + (radii[:, None, None] * dirs[None]).reshape(-1, 3)
    keep = silhouette_consistent(torch.as_tensor(x, dtype=torch.float32), warp, views, fraction=1.0,
                                 dilate_px=0).numpy().reshape(len(radii), len(dirs))
    assert keep[:2].all()  # the ball's inside is in every mask
    assert not keep[2:].any()  # a point beside it leaves the silhouette in the views that see it at the rim
    # a lenient share keeps what only a few views rule out; a wide dilation keeps what is a pixel out
    loose = silhouette_consistent(torch.as_tensor(x, dtype=torch.float32), warp, views, fraction=1.0,
                                  dilate_px=4).numpy().reshape(len(radii), len(dirs))
    assert loose[2].all() and not loose[3].any()


def test_silhouette_votes_are_the_views_heading_weights(pgi_run):
    root, subject, _ = pgi_run
    _, _, _, meta = load_checkpoint(root / "models" / "nerf4d" / "ball" / "checkpoint.pt")
    warp = warp_of(PreparedSubject(subject), meta)
    views = load_views(PreparedSubject(subject), warp, list(meta["cameras"]))
    rng = np.random.default_rng(0)
    x = torch.as_tensor(ball_centre(subject) + rng.uniform(-1.4, 1.4, (400, 3)) * RADIUS, dtype=torch.float32)
    # oracle: each view's verdict from its own projection, weighted by the sampler's weights of its sector
    w = warp.canonical_weights(x)
    inside = np.ones((len(views), len(x)), bool)
    for v, cam in enumerate(views.cams):
        uv, z = project(warp.forward(x, int(views.times[v]), w), cam)
        px = np.floor(uv.numpy()).astype(int)
        H, W = views.mask.shape[1:]
        seen = (z.numpy() > 1e-6) & (px[:, 0] >= 0) & (px[:, 0] < W) & (px[:, 1] >= 0) & (px[:, 1] < H)
        inside[v, seen] = views.mask.numpy()[v, px[seen, 1], px[seen, 0]] >= 0.5
    votes = heading_weights(view_headings(warp, views), 12, 1.0).numpy()
    assert len(set(votes.tolist())) > 1  # the ball's 16 views share 12 sectors unevenly: the weights differ
    share = (votes[:, None] * inside).sum(0) / votes.sum()
    for f in (0.8, 0.95):
        got = silhouette_consistent(x, warp, views, fraction=f, dilate_px=0, balance=1.0, bins=12).numpy()
        assert (got == (share >= f - 1e-9)).all()
        uniform = silhouette_consistent(x, warp, views, fraction=f, dilate_px=0, balance=0.0).numpy()
        assert (uniform == (inside.mean(0) >= f - 1e-9)).all()
    assert (share >= 0.95).sum() != (inside.mean(0) >= 0.95).sum()  # the weights changed some verdicts


def test_distill_drops_voxels_outside_the_silhouettes(pgi_run, tmp_path):
    import shutil

    root, _, _ = pgi_run
    metrics = {}
    for name, fraction in (("off", 0.0), ("strict", 1.0)):
        dest = tmp_path / name
        for part in ("data/prepared", "data/template", "models/nerf4d"):
            shutil.copytree(root / part, dest / part)
        cfg = compose([f"paths.root={dest}", "subject.name=ball", "profile=tiny",
                       f"distill.silhouette_fraction={fraction}", "distill.silhouette_dilate_px=0"])
        run_stage("distill", cfg)
        metrics[name] = json.loads((dest / "data" / "canonical" / "ball" / "pgi_metrics.json").read_text())
    off, strict = metrics["off"], metrics["strict"]
    assert off["outside_voxels"] == 0 and strict["outside_voxels"] > 0
    assert strict["surviving_voxels"] + strict["outside_voxels"] == off["surviving_voxels"]


def test_a_checkpoint_with_the_retired_skirt_weights_is_refused(ball_subject):
    """Checkpoints up to commit 0429a94 record `skin_skirt`: at [0, 0] (off) they load, with it on they cannot."""
    subject = PreparedSubject(ball_subject)
    meta = {"frames": [0, 1], "skin_k": 4, "skin_sigma": 0.08}
    assert warp_of(subject, meta).n_views == warp_of(subject, meta | {"skin_skirt": [0.0, 0.0]}).n_views == 2
    with pytest.raises(SmagaError, match=r"skirt-aware weights \(skin_skirt 0.08, 0.14\), an option retired"):
        warp_of(subject, meta | {"skin_skirt": [0.08, 0.14]})
