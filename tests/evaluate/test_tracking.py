"""The tracking errors on hand-made trajectories, and against a brute-force reference."""

import numpy as np
import pytest

from smaga.evaluate import geometry


def _rotation_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture
def patch():
    rng = np.random.default_rng(0)
    vertices0 = rng.uniform(-0.2, 0.2, (50, 3))
    centres0 = vertices0[rng.integers(0, 50, 80)] + rng.normal(0, 0.01, (80, 3))
    return vertices0, centres0


def test_centres_that_follow_a_translation_score_zero(patch):
    vertices0, centres0 = patch
    ties = geometry.tie(vertices0, centres0, k=4)
    shift = np.array([0.3, -0.1, 0.05])
    assert geometry.tracking_error(ties, vertices0, centres0, vertices0 + shift, centres0 + shift) == pytest.approx(
        0.0, abs=1e-12)


def test_centres_on_the_vertices_follow_a_rotation_exactly(patch):
    vertices0, _ = patch
    ties = geometry.tie(vertices0, vertices0, k=1)
    moved = vertices0 @ _rotation_z(0.7).T + np.array([0.0, 0.2, 0.0])
    assert geometry.tracking_error(ties, vertices0, vertices0, moved, moved) == pytest.approx(0.0, abs=1e-12)


def test_frozen_centres_score_the_motion_s_amplitude(patch):
    vertices0, centres0 = patch
    ties = geometry.tie(vertices0, centres0, k=4)
    moved = vertices0 @ _rotation_z(0.5).T
    amplitude = np.linalg.norm(moved - vertices0, axis=1).mean()
    assert geometry.tracking_error(ties, vertices0, centres0, moved, centres0) == pytest.approx(amplitude)


def test_centres_that_lag_by_half_score_half_the_shift(patch):
    vertices0, centres0 = patch
    ties = geometry.tie(vertices0, centres0, k=4)
    shift = np.array([0.0, 0.0, 0.4])
    error = geometry.tracking_error(ties, vertices0, centres0, vertices0 + shift, centres0 + shift / 2)
    assert error == pytest.approx(0.2)


def test_tracking_matches_a_brute_force_reference():
    rng = np.random.default_rng(1)
    vertices0, centres0 = rng.normal(size=(30, 3)), rng.normal(size=(40, 3))
    vertices, centres = vertices0 + rng.normal(size=(30, 3)), centres0 + rng.normal(size=(40, 3))
    k = 3
    want = []
    for v0, v in zip(vertices0, vertices):
        dist = np.linalg.norm(centres0 - v0, axis=1)
        near = np.argsort(dist)[:k]
        w = 1.0 / (dist[near] + geometry.TIE_EPS)
        w /= w.sum()
        want.append(np.linalg.norm((v - v0) - (w[:, None] * (centres[near] - centres0[near])).sum(0)))
    ties = geometry.tie(vertices0, centres0, k)
    assert geometry.tracking_error(ties, vertices0, centres0, vertices, centres) == pytest.approx(np.mean(want))


def test_tie_takes_every_centre_when_k_exceeds_them():
    ties = geometry.tie(np.zeros((2, 3)), np.eye(3), k=8)
    assert ties.index.shape == (2, 3) and np.allclose(ties.weight.sum(1), 1.0)
