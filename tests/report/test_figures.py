"""The report's figure inputs on their own: DVCLive curves, PGI scores, the turntable's cameras and renders,
and the provenance line (a real git repository, made in a temporary folder)."""

import json
import math
import subprocess

import numpy as np
import pytest

from smaga.errors import SmagaError
from smaga.io.ply import GaussianPly, write_ply
from smaga.render import RenderConfig
from smaga.report.canonical import ELEVATION_DEG, FOV_DEG, orbit_cameras, pgi_section, turntable_frames
from smaga.report.provenance import NO_GIT, git_commit
from smaga.report.training import read_curve


def test_curves_are_read_by_column_name(tmp_path):
    """Some DVCLive versions write a timestamp column first; rows come back in step order."""
    path = tmp_path / "total.tsv"
    path.write_text("timestamp\tstep\ttotal\n1700000002\t20\t0.25\n1700000001\t10\t0.5\n")
    curve = read_curve(path, "total")
    assert list(curve.columns) == ["step", "total"]
    assert curve["step"].tolist() == [10, 20] and curve["total"].tolist() == [0.5, 0.25]


@pytest.mark.parametrize("text, message", [
    ("step\ttotal\n0\tabc\n", "non-numeric value"),
    ("step\trgb\n0\t1.0\n", "no column 'total' \\(header: step, rgb\\)"),
    ("", "not a DVCLive .tsv"),
])
def test_a_bad_curve_names_the_file(tmp_path, text, message):
    path = tmp_path / "total.tsv"
    path.write_text(text)
    with pytest.raises(SmagaError, match=rf"total.tsv: {message}"):
        read_curve(path, "total")


def test_pgi_scores_without_ground_truth_are_absent(tmp_path):
    (tmp_path / "pgi_metrics.json").write_text(json.dumps({"n_gaussians": 10, "ground_truth": False}))
    section = pgi_section(tmp_path)
    assert section["uri"] is None and len(section["absent"]) == 5 and "no ground truth" in section["why"]
    (tmp_path / "pgi_metrics.json").write_text("{")
    with pytest.raises(SmagaError, match=r"pgi_metrics.json: invalid JSON"):
        pgi_section(tmp_path)


def test_orbit_cameras_circle_the_vertical_axis():
    """Oracle: each camera is a rotation, the centre projects to the image centre, every eye is at one
    distance and height, and the eyes turn about z by 2 pi / views (the first in front, at -y)."""
    centre = np.array([0.3, -0.2, 0.9])
    viewmats, K = orbit_cameras(centre, 0.5, 8, 64)
    eyes = []
    for M in viewmats:
        R, t = M[:3, :3], M[:3, 3]
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        p = K @ (R @ centre + t)
        np.testing.assert_allclose(p[:2] / p[2], [32.0, 32.0], atol=1e-9)
        eyes.append(-R.T @ t - centre)
    eyes = np.array(eyes)
    assert np.ptp(np.linalg.norm(eyes, axis=1)) < 1e-12 and np.ptp(eyes[:, 2]) < 1e-12 and eyes[0, 2] > 0
    azimuth = np.unwrap(np.arctan2(eyes[:, 0], -eyes[:, 1]))
    np.testing.assert_allclose(np.diff(azimuth), 2 * np.pi / 8, atol=1e-12)
    assert abs(eyes[0, 0]) < 1e-12 and eyes[0, 1] < 0


def test_turntable_renders_where_a_pinhole_projects(tmp_path):
    """Small Gaussians about (0, 0, 1): red at +x, blue at -x, green at +-0.3 y (so the box's half diagonal is
    sqrt(0.1^2 + 0.3^2)). From the front red and blue sit on the middle row at 64 +- f 0.1 / d; a quarter turn
    on, both are on the middle column, red (nearer) below the centre and blue above, the cameras looking down
    by ELEVATION_DEG. Green has equal red and blue, so it weighs nothing in either centroid."""
    rgb = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    write_ply(tmp_path / "g.ply", GaussianPly(
        means=np.array([[0.1, 0.0, 1.0], [-0.1, 0.0, 1.0], [0.0, 0.3, 1.0], [0.0, -0.3, 1.0]]),
        sh_dc=(rgb - 0.5) / 0.28209479177387814, sh_rest=np.zeros((4, 0, 3)), opacity_logits=np.full(4, 6.0),
        log_scales=np.full((4, 3), np.log(0.006)), quats=np.tile([1.0, 0.0, 0.0, 0.0], (4, 1))))
    frames = turntable_frames(tmp_path / "g.ply", RenderConfig())
    half, elev = math.radians(FOV_DEG) / 2, math.radians(ELEVATION_DEG)
    f, d = 64 / math.tan(half), 1.05 * math.hypot(0.1, 0.3) / math.tan(half)

    def centroid(img, channel):  # of (that channel - the other colour channel) over white: the blob's alpha
        rgb = img.astype(np.float64) / 255
        w = np.clip(rgb[..., channel] - rgb[..., 2 - channel], 0, None)
        v, u = np.mgrid[0:128, 0:128] + 0.5
        return (w * u).sum() / w.sum(), (w * v).sum() / w.sum(), w.sum()

    red_u, red_v, _ = centroid(frames[0], 0)
    blue_u, blue_v, _ = centroid(frames[0], 2)
    assert red_u == pytest.approx(64 + f * 0.1 / d, abs=0.5) and red_v == pytest.approx(64, abs=0.5)
    assert blue_u == pytest.approx(64 - f * 0.1 / d, abs=0.5) and blue_v == pytest.approx(64, abs=0.5)
    red_u, red_v, _ = centroid(frames[6], 0)
    assert red_u == pytest.approx(64, abs=0.5)
    assert red_v == pytest.approx(64 + f * 0.1 * math.sin(elev) / (d - 0.1 * math.cos(elev)), abs=0.5)
    blue_u, blue_v, _ = centroid(frames[6], 2)
    assert blue_u == pytest.approx(64, abs=0.5)
    assert blue_v == pytest.approx(64 - f * 0.1 * math.sin(elev) / (d + 0.1 * math.cos(elev)), abs=0.5)


def test_turntable_rejects_a_bad_ply(tmp_path):
    (tmp_path / "g.ply").write_bytes(b"not a ply")
    with pytest.raises(SmagaError, match=r"g.ply: not a PLY file"):
        turntable_frames(tmp_path / "g.ply", RenderConfig())


def _git(repo, *args):
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=repo, check=True,
                   capture_output=True)


def test_commit_is_short_head_and_dirty_only_for_src(tmp_path):
    assert git_commit(tmp_path) == NO_GIT
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "a.py").write_text("x = 1\n")
    (tmp_path / "dvc.lock").write_text("a\n")
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "add", ".")
    _git(tmp_path, "commit", "-q", "-m", "c")
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=tmp_path, capture_output=True,
                          text=True).stdout.strip()
    (tmp_path / "reports").mkdir()
    assert git_commit(tmp_path / "reports") == head  # paths.root inside the repository
    (tmp_path / "dvc.lock").write_text("b\n")  # the pipeline rewrites this as it runs
    assert git_commit(tmp_path) == head
    (tmp_path / "src" / "a.py").write_text("x = 2\n")
    assert git_commit(tmp_path) == head + "+dirty"
