import numpy as np

from smaga.distill.surface import coverage, dense_surface, precision, sample_surface

SQUARE_V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [5, 5, 5]])  # plus an unused vertex
SQUARE_F = np.array([[0, 1, 2], [0, 2, 3]])


def test_surface_samples_are_uniform_on_the_mesh():
    p = sample_surface(SQUARE_V, SQUARE_F, 20000, np.random.default_rng(0))
    assert p.shape == (20000, 3)
    assert np.abs(p[:, 2]).max() < 1e-12 and p[:, :2].min() >= 0 and p[:, :2].max() <= 1
    np.testing.assert_allclose(p[:, :2].mean(0), [0.5, 0.5], atol=0.01)
    # uniform in area: each quarter of the square gets a quarter of the samples
    quarter = ((p[:, 0] < 0.5) & (p[:, 1] < 0.5)).mean()
    assert abs(quarter - 0.25) < 0.01


def test_point_cloud_bodies_use_their_vertices():
    faces = np.zeros((0, 3), np.int64)
    rng = np.random.default_rng(0)
    assert sample_surface(SQUARE_V, faces, 10, rng).shape == (5, 3)
    sub = sample_surface(SQUARE_V, faces, 3, rng)
    assert sub.shape == (3, 3) and all(any(np.array_equal(s, v) for v in SQUARE_V) for s in sub)
    assert dense_surface([(SQUARE_V, faces)], 100, rng).shape == (5, 3)


def test_coverage_and_precision():
    centres = np.array([[0.0, 0, 0], [1, 0, 0]])
    targets = np.array([[0.0, 0, 0.02], [1, 0, 0.05], [0.5, 0, 0]])
    assert coverage(targets, centres, 0.03) == 1 / 3
    assert coverage(targets, np.zeros((0, 3)), 0.03) == 0.0
    assert precision(centres, np.array([[0.0, 0.0, 0.01]]), 0.03) == 0.5
