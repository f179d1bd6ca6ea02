"""The velocity-encoded Gaussian graph's static part: voxel downsampling, node Gaussians, kNN edges, A_ij.

Everything here is numpy on [N, ...] arrays; the stage (`smaga.graph.stage`) does the file IO.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

# Voxel-size bisection steps: each halves the log-interval, 40 steps resolve the size to ~1e-10 relative.
_BISECT_STEPS = 40


@dataclass
class Gaussians:
    """A set of 3D Gaussians in the 3DGS parameterisation (the .ply fields, as arrays)."""

    means: np.ndarray  # [N, 3]
    colours_dc: np.ndarray  # [N, 3] f_dc (SH degree-0 coefficients)
    opacity_logit: np.ndarray  # [N]
    log_scales: np.ndarray  # [N, 3]
    quats: np.ndarray  # [N, 4] w x y z

    def __post_init__(self) -> None:
        N = self.means.shape[0]
        for name, shape in (("means", (N, 3)), ("colours_dc", (N, 3)), ("opacity_logit", (N,)),
                            ("log_scales", (N, 3)), ("quats", (N, 4))):
            arr = getattr(self, name)
            assert arr.shape == shape, f"{name} {arr.shape} != {shape}"

    def __len__(self) -> int:
        return self.means.shape[0]


@dataclass
class Graph:
    """Nodes (the rendered primitives) and directed edges sender -> receiver with their rest geometry."""

    nodes: Gaussians  # M node Gaussians; nodes.means are the canonical node positions X [M, 3]
    senders: np.ndarray  # [E] int64 j of edge j -> i
    receivers: np.ndarray  # [E] int64 i
    adjacency: np.ndarray  # [E] A_ij = exp(-d_ij^2 / rho_a^2)
    rest_offsets: np.ndarray  # [E, 3] L_rest: x_j - x_i in canonical space
    rho_a: float
    assignment: np.ndarray  # [N] node index of every canonical Gaussian

    @property
    def rest_lengths(self) -> np.ndarray:
        """[E] |L_rest|."""
        return np.linalg.norm(self.rest_offsets, axis=1)


def voxel_assign(points: np.ndarray, voxel: float) -> tuple[np.ndarray, int]:
    """Index of each point's occupied voxel: points [N, 3] -> (assign [N] in [0, M), M)."""
    assert points.ndim == 2 and points.shape[1] == 3, f"points {points.shape} != [N, 3]"
    cells = np.floor((points - points.min(0)) / voxel).astype(np.int64)
    _, assign = np.unique(cells, axis=0, return_inverse=True)
    assign = assign.reshape(-1)
    return assign, int(assign.max()) + 1 if len(assign) else 0


def voxel_size_for(points: np.ndarray, n_nodes: int) -> float:
    """The smallest voxel size (to bisection precision) that leaves at most `n_nodes` occupied voxels."""
    assert n_nodes >= 1, f"n_nodes {n_nodes} < 1"
    extent = float(np.ptp(points, axis=0).max()) or 1.0
    lo, hi = math.log(extent * 1e-6), math.log(extent * 2.0)  # hi: one voxel holds everything
    for _ in range(_BISECT_STEPS):
        mid = 0.5 * (lo + hi)
        if voxel_assign(points, math.exp(mid))[1] <= n_nodes:
            hi = mid
        else:
            lo = mid
    return math.exp(hi)


def merge_gaussians(g: Gaussians, assign: np.ndarray, M: int) -> Gaussians:
    """One Gaussian per voxel by opacity-weighted moment matching (mean and covariance of the mixture).

    Colour is the opacity-weighted mean; opacity is the cluster's largest, so a merged blob stays as opaque as
    the most solid Gaussian it replaces (a mean would thin out the silhouette).
    """
    from smaga.body.rotations import matrix_to_quat, quat_to_matrix
    import torch

    assert assign.shape == (len(g),), f"assign {assign.shape} != ({len(g)},)"
    alpha = 1.0 / (1.0 + np.exp(-g.opacity_logit.astype(np.float64)))
    w = alpha + 1e-6
    wsum = np.bincount(assign, w, M)
    mean = np.stack([np.bincount(assign, w * g.means[:, a], M) for a in range(3)], 1) / wsum[:, None]
    colour = np.stack([np.bincount(assign, w * g.colours_dc[:, a], M) for a in range(3)], 1) / wsum[:, None]
    R = quat_to_matrix(torch.from_numpy(g.quats.astype(np.float64))).numpy()
    S2 = np.exp(2.0 * g.log_scales.astype(np.float64))
    cov_k = np.einsum("nab,nb,ncb->nac", R, S2, R)
    d = g.means - mean[assign]
    second = (cov_k + d[:, :, None] * d[:, None, :]) * w[:, None, None]
    cov = np.zeros((M, 3, 3))
    np.add.at(cov, assign, second)
    cov /= wsum[:, None, None]
    evals, evecs = np.linalg.eigh(cov)
    evecs[:, :, 0] *= np.sign(np.linalg.det(evecs))[:, None]  # a proper rotation (det +1)
    quats = matrix_to_quat(torch.from_numpy(evecs)).numpy()
    amax = np.zeros(M)
    np.maximum.at(amax, assign, alpha)
    amax = np.clip(amax, 1e-4, 1 - 1e-4)
    return Gaussians(
        means=mean.astype(np.float32),
        colours_dc=colour.astype(np.float32),
        opacity_logit=np.log(amax / (1 - amax)).astype(np.float32),
        log_scales=(0.5 * np.log(np.maximum(evals, 1e-12))).astype(np.float32),
        quats=quats.astype(np.float32),
    )


def knn_edges(x: np.ndarray, k: int, symmetric: bool) -> tuple[np.ndarray, np.ndarray]:
    """Directed kNN edges sender j -> receiver i for the k nearest other nodes j of every i.

    Args:
        x: [M, 3] node positions.
        k: neighbours per node (clamped to M - 1).
        symmetric: also add i -> j for every j -> i (duplicates removed).
    Returns:
        senders [E], receivers [E] int64, sorted by (receiver, sender).
    """
    assert x.ndim == 2 and x.shape[1] == 3, f"x {x.shape} != [M, 3]"
    M = x.shape[0]
    k = min(k, M - 1)
    if k < 1:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    _, idx = cKDTree(x).query(x, k + 1)
    recv = np.repeat(np.arange(M), k)
    # Drop each node itself whatever rank it got (ties at distance 0 can put a duplicate point first).
    send = np.array([[j for j in row if j != i][:k] for i, row in enumerate(idx)]).reshape(-1)
    if symmetric:
        send, recv = np.concatenate([send, recv]), np.concatenate([recv, send])
    key = np.unique(recv.astype(np.int64) * M + send)
    return (key % M).astype(np.int64), (key // M).astype(np.int64)


def adjacency_weights(d: np.ndarray, rho_a: float) -> np.ndarray:
    """A_ij = exp(-d_ij^2 / rho_a^2) for edge lengths d [E]."""
    assert rho_a > 0, f"rho_a {rho_a} <= 0"
    return np.exp(-(d.astype(np.float64) ** 2) / rho_a**2).astype(np.float32)


def build_graph(g: Gaussians, n_nodes: int, k: int, symmetric: bool, rho_a_scale: float) -> Graph:
    """Canonical Gaussians -> graph of <= n_nodes merged node Gaussians (all Gaussians kept if fewer)."""
    if len(g) <= n_nodes:
        assign, M = np.arange(len(g)), len(g)
    else:
        assign, M = voxel_assign(g.means, voxel_size_for(g.means, n_nodes))
    nodes = merge_gaussians(g, assign, M)
    send, recv = knn_edges(nodes.means.astype(np.float64), k, symmetric)
    offsets = (nodes.means[send] - nodes.means[recv]).astype(np.float32)
    lengths = np.linalg.norm(offsets, axis=1)
    rho_a = rho_a_scale * float(np.median(lengths)) if len(lengths) else 1.0
    return Graph(nodes=nodes, senders=send, receivers=recv, adjacency=adjacency_weights(lengths, rho_a),
                 rest_offsets=offsets, rho_a=rho_a, assignment=assign.astype(np.int64))
