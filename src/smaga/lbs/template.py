"""The naked body template the LBS baseline binds its Gaussians to, and per-point template weights.

A template is a triangle mesh in canonical space (the world space of the canonical frame) with per-vertex
skinning weights over the subject's joints: the rest-pose body of `smaga template` (fitted to the pose file,
never read from ground truth) posed at the canonical frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from scipy.spatial import cKDTree

from smaga.errors import SmagaError
from smaga.io.subject import Poses


@dataclass
class Template:
    vertices: np.ndarray  # [V, 3] canonical-frame vertices (metres, world)
    faces: np.ndarray  # [F, 3] int triangle indices
    weights: np.ndarray  # [V, J] skinning weights, rows sum to 1

    def __post_init__(self) -> None:
        V = self.vertices.shape[0]
        assert self.vertices.shape == (V, 3), f"vertices {self.vertices.shape} != [V, 3]"
        assert self.faces.ndim == 2 and self.faces.shape[1] == 3, f"faces {self.faces.shape} != [F, 3]"
        assert self.weights.ndim == 2 and self.weights.shape[0] == V, f"weights {self.weights.shape} != [{V}, J]"
        self._tree = cKDTree(self.vertices)

    def nearest_weights(self, points: torch.Tensor) -> torch.Tensor:
        """Template weights of each point's nearest vertex: points [N, 3] -> [N, J] (same dtype/device)."""
        return nearest_vertex_weights(points, self._tree, self.weights)


def load_template(path: Path, poses: Poses, frame: int) -> Template:
    """The body template of `smaga template` (file `path`) posed at global frame `frame` of `poses`; SmagaError
    names a bad file."""
    from smaga.template import read_template

    body = read_template(path, len(poses.joint_names))
    if not 0 <= frame < len(poses.rotations):
        raise SmagaError(f"{path}: canonical frame {frame} outside the {len(poses.rotations)} frames of poses.npz")
    return Template(vertices=body.posed(poses, [frame])[0], faces=body.faces, weights=body.weights)


def nearest_vertex_weights(points: torch.Tensor, tree: cKDTree, weights: np.ndarray) -> torch.Tensor:
    """Per-point weights copied from the nearest template vertex (no gradient: a lookup, not a function).

    Args:
        points: [N, 3] query points in canonical space.
        tree: KD-tree over the template vertices [V, 3].
        weights: [V, J] per-vertex weights.
    Returns:
        [N, J] weights, dtype and device of `points`.
    """
    assert points.ndim == 2 and points.shape[1] == 3, f"points {tuple(points.shape)} != [N, 3]"
    _, idx = tree.query(points.detach().cpu().double().numpy())
    return torch.as_tensor(weights[idx], dtype=points.dtype, device=points.device)


def sample_surface(
    vertices: np.ndarray, faces: np.ndarray, n: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Area-uniform random points on a triangle mesh.

    Args:
        vertices: [V, 3]; faces: [F, 3]; n: number of samples; rng: the only source of randomness.
    Returns:
        points [n, 3] and unit face normals [n, 3] (zero for degenerate faces).
    """
    assert vertices.ndim == 2 and vertices.shape[1] == 3, f"vertices {vertices.shape} != [V, 3]"
    assert faces.ndim == 2 and faces.shape[1] == 3, f"faces {faces.shape} != [F, 3]"
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    cross = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    if area.sum() <= 0:
        raise SmagaError("body template: every triangle has zero area")
    face = rng.choice(len(faces), size=n, p=area / area.sum())
    # the square-root trick makes (u, v) uniform over the triangle rather than bunched at a corner
    r1, r2 = np.sqrt(rng.random(n)), rng.random(n)
    u, v = 1.0 - r1, r1 * (1.0 - r2)
    points = u[:, None] * a[face] + v[:, None] * b[face] + (1.0 - u - v)[:, None] * c[face]
    normals = cross[face] / np.maximum(np.linalg.norm(cross[face], axis=1, keepdims=True), 1e-12)
    return points, normals


def mean_spacing(points: np.ndarray) -> float:
    """Mean distance from each point [N, 3] to its nearest other point (metres)."""
    assert points.ndim == 2 and points.shape[1] == 3 and len(points) >= 2, f"points {points.shape}"
    dist, _ = cKDTree(points).query(points, k=2)
    return float(dist[:, 1].mean())
