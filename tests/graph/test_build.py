"""The graph stage's pieces against brute-force oracles."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from smaga.body.rotations import matrix_to_quat
from smaga.errors import SmagaError
from smaga.graph.build import Gaussians, adjacency_weights, build_graph, knn_edges, merge_gaussians, voxel_assign
from smaga.graph.io import load_graph, save_graph
from tests.helpers.smad_scene import skirt_gaussians


def _oracle_edges(x: np.ndarray, k: int, symmetric: bool) -> set[tuple[int, int]]:
    d = np.linalg.norm(x[:, None] - x[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    edges = {(int(j), i) for i in range(len(x)) for j in np.argsort(d[i])[:k]}
    return edges | {(i, j) for j, i in edges} if symmetric else edges


@pytest.mark.parametrize("symmetric", [True, False])
def test_knn_matches_brute_force(symmetric):
    x = np.random.default_rng(0).normal(size=(60, 3))
    send, recv = knn_edges(x, 5, symmetric)
    assert set(zip(send.tolist(), recv.tolist())) == _oracle_edges(x, 5, symmetric)
    assert (send != recv).all()


def test_adjacency_formula():
    d = np.array([0.0, 0.1, 0.2])
    np.testing.assert_allclose(adjacency_weights(d, 0.1), np.exp(-(d**2) / 0.01), rtol=1e-6)


def test_voxel_downsampling_respects_target_and_keeps_small_sets():
    g = skirt_gaussians(400)
    graph = build_graph(g, 50, 6, True, 1.0)
    assert 40 <= len(graph.nodes) <= 50  # the bisection lands close below the target
    assert graph.assignment.shape == (400,) and graph.assignment.max() == len(graph.nodes) - 1
    assert len(build_graph(g, 1000, 6, True, 1.0).nodes) == 400
    np.testing.assert_allclose(graph.rest_lengths, np.linalg.norm(
        graph.nodes.means[graph.senders] - graph.nodes.means[graph.receivers], axis=1), rtol=1e-5)
    np.testing.assert_allclose(graph.rho_a, np.median(graph.rest_lengths), rtol=1e-6)


def test_voxel_assign_counts_cells():
    pts = np.array([[0.0, 0, 0], [0.05, 0, 0], [0.15, 0, 0], [0.0, 0.3, 0]])
    assign, M = voxel_assign(pts, 0.1)
    assert M == 3 and assign[0] == assign[1] and len(set(assign.tolist())) == 3


def test_merge_is_moment_matching():
    """Two equal-weight isotropic Gaussians at +-a on x: mean 0, variance s^2 + a^2 along x, s^2 across."""
    a, s = 0.1, 0.02
    R = np.eye(3)[None].repeat(2, 0)
    g = Gaussians(means=np.array([[a, 0, 0], [-a, 0, 0]]), colours_dc=np.array([[1.0, 0, 0], [0, 1.0, 0]]),
                  opacity_logit=np.zeros(2), log_scales=np.full((2, 3), np.log(s)),
                  quats=matrix_to_quat(torch.from_numpy(R)).numpy())
    m = merge_gaussians(g, np.zeros(2, np.int64), 1)
    np.testing.assert_allclose(m.means, 0.0, atol=1e-7)
    np.testing.assert_allclose(np.sort(np.exp(2 * m.log_scales[0])), [s**2, s**2, s**2 + a**2], rtol=1e-4)
    np.testing.assert_allclose(m.colours_dc, [[0.5, 0.5, 0.0]], rtol=1e-6)


def test_graph_options_are_read():
    g = skirt_gaussians(300)
    base = build_graph(g, 60, 4, True, 1.0)
    assert len(build_graph(g, 60, 4, False, 1.0).senders) < len(base.senders)
    assert len(build_graph(g, 60, 6, True, 1.0).senders) > len(base.senders)
    assert not np.allclose(build_graph(g, 60, 4, True, 2.0).adjacency, base.adjacency)
    assert len(build_graph(g, 30, 4, True, 1.0).nodes) < len(base.nodes)


def test_save_load_roundtrip_and_errors(tmp_path):
    graph = build_graph(skirt_gaussians(200), 40, 5, True, 1.0)
    path = tmp_path / "g" / "graph.npz"
    save_graph(path, graph)
    back = load_graph(path)
    np.testing.assert_array_equal(back.senders, graph.senders)
    np.testing.assert_array_equal(back.nodes.means, graph.nodes.means)
    assert back.rho_a == graph.rho_a
    with pytest.raises(SmagaError, match="not found"):
        load_graph(tmp_path / "missing.npz")
    bad = dict(np.load(path))
    bad["senders"] = bad["senders"] + 10_000
    np.savez(tmp_path / "bad.npz", **bad)
    with pytest.raises(SmagaError, match="bad.npz.*out of range"):
        load_graph(tmp_path / "bad.npz")
