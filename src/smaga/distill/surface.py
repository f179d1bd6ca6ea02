"""Surface sampling (the naked-template initialisation) and the PGI figures against ground truth."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def sample_surface(vertices: np.ndarray, faces: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """n points [n, 3] uniform by area on a triangle mesh (vertices [V, 3], faces [F, 3]).

    A mesh without faces is a point cloud: its vertices are returned (n of them without replacement, or all
    when there are fewer than n).
    """
    assert vertices.ndim == 2 and vertices.shape[1] == 3, f"vertices {vertices.shape} != [V, 3]"
    assert faces.ndim == 2 and faces.shape[1] == 3, f"faces {faces.shape} != [F, 3]"
    vertices = np.asarray(vertices, np.float64)
    if len(faces) == 0:
        if len(vertices) <= n:
            return vertices.copy()
        return vertices[np.sort(rng.choice(len(vertices), n, replace=False))]
    tri = vertices[faces]  # [F, 3, 3]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    face = rng.choice(len(faces), n, p=area / area.sum())
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)  # the square root makes the barycentric samples uniform over each triangle
    a, b, c = 1 - s, s * (1 - r2), s * r2
    t = tri[face]
    return a[:, None] * t[:, 0] + b[:, None] * t[:, 1] + c[:, None] * t[:, 2]


def dense_surface(meshes: list[tuple[np.ndarray, np.ndarray]], n: int, rng: np.random.Generator) -> np.ndarray:
    """Vertices plus n area samples of each mesh: a point stand-in [M, 3] for distances to the surface."""
    pts = [np.asarray(v, np.float64) for v, _ in meshes]
    pts += [sample_surface(v, f, n, rng) for v, f in meshes if len(f)]
    return np.concatenate(pts)


def coverage(targets: np.ndarray, centres: np.ndarray, radius: float) -> float:
    """Share of target points [M, 3] with a centre [K, 3] within `radius`."""
    if len(targets) == 0:
        return float("nan")
    if len(centres) == 0:
        return 0.0
    d, _ = cKDTree(centres).query(targets, k=1)
    return float((d <= radius).mean())


def precision(centres: np.ndarray, surface: np.ndarray, radius: float) -> float:
    """Share of centres [K, 3] within `radius` of a surface sample [M, 3]."""
    return coverage(centres, surface, radius)
