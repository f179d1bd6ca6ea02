"""Posing by LBS against hand-computed values; the covariance factorisation; nearest-vertex weights."""

from __future__ import annotations

import math

import numpy as np
import torch

from smaga.io.subject import Poses
from smaga.lbs.skinning import blend, bone_transforms, pose_gaussians
from smaga.lbs.template import Template, sample_surface


def _rot_z90() -> torch.Tensor:
    return torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def test_pose_gaussians_matches_hand_computation():
    # bone 0: translate by +x; bone 1: rotate 90 degrees about z (x -> y)
    B = torch.eye(4).repeat(2, 1, 1)
    B[0, 0, 3] = 1.0
    B[1, :3, :3] = _rot_z90()
    weights = torch.tensor([[0.5, 0.5], [1.0, 0.0]])
    means = torch.tensor([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    rot_x90 = torch.tensor([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # y -> z, z -> -y
    rotmats = torch.stack([torch.eye(3), rot_x90])
    scales = torch.tensor([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])

    posed, cov = pose_gaussians(means, rotmats, scales, blend(weights, B))

    # Gaussian 0: x' = 0.5 (2, 0, 0) + 0.5 (0, 1, 0); A3 = 0.5 (I + Rz), A3 S = [[.5, -1, 0], [.5, 1, 0], [0, 0, 3]]
    # Gaussian 1: pure translation; R diag(1, 4, 9) R^T with R = Rx(90) swaps the y and z variances
    expected_means = torch.tensor([[1.0, 0.5, 0.0], [1.0, 0.0, 1.0]])
    expected_cov = torch.tensor([
        [[1.25, -0.75, 0.0], [-0.75, 1.25, 0.0], [0.0, 0.0, 9.0]],
        [[1.0, 0.0, 0.0], [0.0, 9.0, 0.0], [0.0, 0.0, 4.0]],
    ])  # fmt: skip
    torch.testing.assert_close(posed, expected_means)
    torch.testing.assert_close(cov, expected_cov)


def test_bone_transforms_are_identity_at_the_canonical_frame_and_relative_elsewhere():
    rot = np.zeros((3, 2, 3), np.float32)
    rot[1, 1, 2] = math.pi / 2  # frame 1: joint 1 turns 90 degrees about z
    transl = np.array([[0, 0, 1.0], [0, 0, 1.0], [1.0, 0, 1.0]], np.float32)
    poses = Poses(["root", "child"], np.array([-1, 0]), np.array([[0, 0, 0], [1.0, 0, 0]], np.float32), rot, transl)
    B = bone_transforms(poses, [0, 1, 2], canonical=0)
    torch.testing.assert_close(B[0], torch.eye(4).repeat(2, 1, 1))
    # frame 1: the child rotates about its joint (1, 0, 1) in the canonical frame; the root does not move
    p = torch.tensor([2.0, 0.0, 1.0, 1.0])
    torch.testing.assert_close(B[1, 1] @ p, torch.tensor([1.0, 1.0, 1.0, 1.0]), atol=1e-6, rtol=0)
    torch.testing.assert_close(B[1, 0], torch.eye(4))
    # frame 2: everything shifted by +x
    torch.testing.assert_close(B[2, 0] @ p, torch.tensor([3.0, 0.0, 1.0, 1.0]))


def test_nearest_vertex_weights_on_a_toy_mesh():
    verts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float64)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    weights = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0.5, 0]], np.float64)
    tmpl = Template(verts, faces, weights)
    q = torch.tensor([[0.1, 0.1, 0.2], [0.9, 0.2, 0.0], [0.8, 0.7, -0.1], [0.2, 0.95, 0.0], [0.45, 0.4, 0.0]])
    w = tmpl.nearest_weights(q)
    expected = torch.tensor([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0.5, 0], [1, 0, 0]], dtype=torch.float32)
    torch.testing.assert_close(w, expected)
    points, normals = sample_surface(verts, faces, 500, np.random.default_rng(0))
    assert np.allclose(points[:, 2], 0) and (points[:, :2] >= 0).all() and (points[:, :2] <= 1).all()
    assert np.allclose(np.abs(normals[:, 2]), 1)
