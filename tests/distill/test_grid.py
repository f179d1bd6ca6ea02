import numpy as np
import pytest
import torch

from smaga.distill.grid import (
    cluster_means,
    frame_samples,
    knn_scale,
    time_averaged_density,
    voxel_clusters,
)
from smaga.errors import SmagaError
from smaga.nerf4d import FieldSpec, NeRF4D


def _model(n_times=6):
    torch.manual_seed(0)
    m = NeRF4D(FieldSpec([6, 10], 8, 4, 16, 4), np.zeros(3), np.ones(3), n_times)
    with torch.no_grad():  # a genuinely time-dependent density
        for s in m.field.scales:
            s.time.uniform_(0.2, 3.0)
    return m.eval()


def test_time_average_matches_a_brute_force_oracle():
    m = _model()
    pts = torch.rand(7, 3)
    times = frame_samples(m.n_times, 3)
    got = time_averaged_density(m, pts, times, chunk=4)  # chunks smaller than a point's times
    with torch.no_grad():
        ref = torch.stack([
            torch.stack([m.canonical(p[None], torch.tensor([int(t)]))[0][0] for t in times]).mean() for p in pts
        ])
    torch.testing.assert_close(got, ref)
    assert not torch.allclose(got, time_averaged_density(m, pts, torch.tensor([0])))  # time really matters


def test_time_average_reports_its_progress_on_stderr(capsys):
    time_averaged_density(_model(), torch.rand(7, 3), torch.arange(3), chunk=6)  # 2 points a chunk: 4 chunks
    out, err = capsys.readouterr()
    assert "distill: density: 100%" in err and "4/4" in err and not out


def test_frame_samples():
    assert frame_samples(10, 0).tolist() == list(range(10))
    assert frame_samples(10, 3).tolist() == [0, 4, 9]  # numpy rounds 4.5 to even
    assert frame_samples(4, 9).tolist() == [0, 1, 2, 3]


def test_voxel_clusters_match_a_brute_force_grouping():
    pts = np.random.default_rng(0).uniform(0, 1, (300, 3))
    lo = np.zeros(3)
    labels, size = voxel_clusters(pts, 40, lo, 0.01)
    assert labels.max() + 1 <= 40
    groups = {}
    for i, p in enumerate(pts):  # the oracle: a dict of cells
        groups.setdefault(tuple(np.floor((p - lo) / size).astype(int)), []).append(i)
    assert sorted(sorted(np.flatnonzero(labels == k).tolist()) for k in range(labels.max() + 1)) == sorted(groups.values())
    # the side is the smallest that fits: a slightly smaller one gives too many cells
    assert len({tuple(np.floor((p - lo) / (size * 0.99)).astype(int)) for p in pts}) > 40
    # few points: one cluster each
    assert voxel_clusters(pts[:10], 40, lo, 0.01)[0].max() + 1 == 10
    with pytest.raises(SmagaError, match="n_gaussians"):
        voxel_clusters(pts, 0, lo, 0.01)


def test_cluster_means_and_scales():
    values = np.array([[0.0, 0.0], [2.0, 4.0], [10.0, 10.0]])
    labels = np.array([0, 0, 1])
    w = np.array([1.0, 3.0, 5.0])
    np.testing.assert_allclose(cluster_means(values, labels, w), [[1.5, 3.0], [10.0, 10.0]])
    line = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0]])
    np.testing.assert_allclose(knn_scale(line, k=2), [1.5, 1.0, 1.0, 1.0, 1.5])
