"""Garment construction on the procedural body: shape, topology, attachment."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from smaga.errors import SmagaError
from smaga.synth.collision import fit_capsules, signed_distance
from smaga.synth.config import GarmentConfig
from smaga.synth.garment import bind_targets, make_garment

from .conftest import JOINTS, NAMES, TORSO, part_transforms, rest_mesh

R, S = 10, 24


@pytest.fixture(scope="module")
def rest():
    v, _, _ = rest_mesh()
    return v, np.array([JOINTS[n] for n in NAMES])


def build(rest, **kw):
    return make_garment(rest[0], rest[1], NAMES, dataclasses.replace(GarmentConfig(), **kw), R, S)


def test_shape_and_topology(rest):
    cfg = GarmentConfig(kind="skirt", length=0.5, flare=1.8)
    g = make_garment(rest[0], rest[1], NAMES, cfg, R, S)
    assert g.vertices.shape == ((R + 1) * (S + 1), 3) and g.uv.shape == (len(g.vertices), 2)
    assert g.faces.shape == (2 * R * S, 3) and g.faces.min() >= 0 and g.faces.max() < len(g.vertices)
    grid = g.vertices.reshape(R + 1, S + 1, 3)
    np.testing.assert_array_equal(grid[:, S], grid[:, 0])  # the seam twins coincide
    assert np.all(g.weld[g.pinned] == g.pinned[g.weld[g.pinned]])
    # The waist line is at LowerBack, the hem `length` below, the hem flared.
    assert np.allclose(grid[0, :, 2], JOINTS["LowerBack"][2]) and np.allclose(grid[R, :, 2], grid[0, 0, 2] - 0.5)
    r = np.linalg.norm(grid[..., :2], axis=-1)
    assert np.isclose(r[R].mean(), cfg.flare * r[0].mean(), rtol=0.02)
    assert np.allclose(r[0], TORSO["r"] + cfg.clearance, atol=3e-3)
    # Every face's normal points away from the body axis; UVs never jump across a triangle.
    v = g.vertices[g.faces]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    assert np.all(np.einsum("fd,fd->f", n[:, :2], v.mean(1)[:, :2]) > 0)
    assert np.ptp(g.uv[g.faces][..., 0], axis=1).max() <= 1.0 / S + 1e-6
    # Built outside the collider by the clearance, so the first substep starts without contact.
    caps = fit_capsules(rest[0], rest[1], NAMES)
    d, _ = signed_distance(g.vertices.astype(np.float64), *caps.ends(rest[1]), caps)
    assert d.min() >= cfg.clearance - 1e-4


def test_kinds(rest):
    skirt, tight = build(rest, kind="skirt"), build(rest, kind="tight")
    assert len(skirt.bind.vertex) == S + 1 and len(tight.bind.vertex) == len(tight.vertices)
    # A dress hangs from the natural waist: give the torso one at z = 1.08 and it must find it.
    v = rest[0].copy()
    v[:, :2] *= 1.0 - 0.15 * np.exp(-(((v[:, 2] - 1.08) / 0.04) ** 2))[:, None]
    dress = make_garment(v, rest[1], NAMES, GarmentConfig(kind="dress", length=0.3), R, S)
    assert abs(dress.vertices[dress.pinned, 2].mean() - 1.08) < 0.02
    assert dress.vertices[:, 2].min() < JOINTS["Hips"][2]  # and still clears the hips below


def test_bind_follows_rigid_motion(rest):
    g = build(rest, kind="tight")
    R0, t0 = part_transforms(0.7, 0.0)[0]  # the whole body turned by 0.7 rad
    moved = rest[0] @ R0.T + t0
    np.testing.assert_allclose(bind_targets(g.bind, rest[0]), g.vertices[g.bind.vertex], atol=1e-5)
    np.testing.assert_allclose(bind_targets(g.bind, moved), g.vertices[g.bind.vertex] @ R0.T + t0, atol=1e-5)


def test_bad_inputs(rest):
    with pytest.raises(SmagaError, match="kind"):
        build(rest, kind="cape")
    with pytest.raises(SmagaError, match="below the ground"):
        build(rest, length=1.5)
    with pytest.raises(SmagaError, match="missing"):
        make_garment(rest[0], rest[1][1:], NAMES[1:], GarmentConfig(), R, S)
    with pytest.raises(SmagaError, match="rest_joints"):
        make_garment(rest[0], rest[1][:3], NAMES, GarmentConfig(), R, S)
