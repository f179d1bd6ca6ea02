import numpy as np
import pytest
import torch

from smaga.body.bone_weights import (
    bone_distances,
    bone_segments,
    bone_weights,
    leg_bones,
    skirt_weights,
    sparse_weights,
)
from smaga.errors import SmagaError

# a small tree: root -> spine -> head, root -> left hip -> left knee (leaf), root -> right hip (leaf)
PARENTS = np.array([-1, 0, 1, 0, 3, 0])
JOINTS = torch.tensor([[0, 0, 1.0], [0, 0, 1.3], [0, 0, 1.6], [0.1, 0, 0.95], [0.1, 0, 0.5], [-0.1, 0, 0.95]])


def _segment_distance_oracle(p, a, b, n=20001):
    """Distance from p to segment ab by dense sampling of the segment."""
    s = np.linspace(0, 1, n)[:, None]
    return np.linalg.norm(a + s * (b - a) - p, axis=1).min()


def test_segments_cover_every_bone():
    _, _, owner = bone_segments(JOINTS, PARENTS)
    assert sorted(set(owner.tolist())) == list(range(len(PARENTS)))


def test_distances_match_a_brute_force_oracle():
    pts = torch.as_tensor(np.random.default_rng(0).uniform([-0.4, -0.3, 0.3], [0.4, 0.3, 1.8], (40, 3)))
    d = bone_distances(pts, JOINTS, PARENTS).numpy()
    J = JOINTS.numpy()
    for i, p in enumerate(pts.numpy()):
        for j in range(len(PARENTS)):
            children = [c for c in range(len(PARENTS)) if PARENTS[c] == j]
            ends = [J[c] for c in children] or [J[j]]
            ref = min(_segment_distance_oracle(p, J[j], e) for e in ends)
            assert d[i, j] == pytest.approx(ref, abs=1e-4)


def test_per_bone_points_equal_shared_points():
    pts = torch.rand(30, 3, dtype=torch.float64)
    per_bone = pts[:, None].expand(-1, len(PARENTS), 3)
    torch.testing.assert_close(bone_distances(per_bone, JOINTS, PARENTS), bone_distances(pts, JOINTS, PARENTS))


def test_partition_of_unity_and_sparsity():
    pts = torch.as_tensor(np.random.default_rng(1).uniform(-1, 2, (500, 3)))
    w = bone_weights(pts, JOINTS, PARENTS, k=3, sigma=0.05)
    assert w.shape == (500, len(PARENTS))
    assert (w >= 0).all()
    torch.testing.assert_close(w.sum(1), torch.ones(500, dtype=w.dtype))
    assert ((w > 0).sum(1) <= 3).all()
    assert torch.isfinite(w).all()  # far points too (the softmax is shifted by the nearest bone)


def test_nearest_bone_dominates():
    # points near the middle of each bone with a child segment, slightly off-axis
    mids = {0: (JOINTS[0] + JOINTS[1]) / 2, 1: (JOINTS[1] + JOINTS[2]) / 2, 3: (JOINTS[3] + JOINTS[4]) / 2}
    for j, m in mids.items():
        w = bone_weights((m + torch.tensor([0.0, 0.03, 0.0]))[None], JOINTS, PARENTS, k=4, sigma=0.05)
        assert int(w.argmax()) == j
        assert float(w[0, j]) > 0.9


def test_weights_fall_off_with_distance():
    d = torch.tensor([[0.05, 0.1, 0.3, 0.02]])
    idx, w = sparse_weights(d, k=3, sigma=0.1)
    assert idx.tolist() == [[3, 0, 1]]
    assert (w[0, :-1] >= w[0, 1:]).all()


def test_bad_input_raises():
    with pytest.raises(SmagaError, match="parents"):
        bone_distances(torch.zeros(2, 3), JOINTS, np.array([-1, 0, 7, 0, 3, 0]))
    with pytest.raises(SmagaError, match="k=0"):
        bone_weights(torch.zeros(2, 3), JOINTS, PARENTS, k=0)


def test_leg_bones_are_the_subtrees_hanging_below_the_root():
    # joints 3, 4 (left hip, knee) and 5 (right hip) lie below the root; the spine and head above it
    assert leg_bones(PARENTS, JOINTS).tolist() == [False, False, False, True, True, True]


def _skirt(pts, inner=0.08, outer=0.14):
    d = bone_distances(pts, JOINTS, PARENTS)
    legs = leg_bones(PARENTS, JOINTS)
    return d, legs, skirt_weights(d, 3, 0.08, legs, 0, inner, outer)


def test_skirt_weights_hand_the_legs_share_to_the_root_away_from_the_legs():
    pts = torch.as_tensor(np.random.default_rng(2).uniform(-0.5, 0.5, (400, 3)) + [0, 0, 0.8])
    d, legs, (idx, w) = _skirt(pts)
    assert idx.shape == (400, 4) and (idx[:, -1] == 0).all()  # the root is the extra column
    assert (w >= 0).all()
    torch.testing.assert_close(w.sum(1), torch.ones(400, dtype=w.dtype))
    d_leg = d[:, legs].min(1).values
    on_leg_bones = (w * legs[idx]).sum(1)
    # beyond `outer` nothing is left on the legs; within `inner` the plain weights are untouched
    assert float(on_leg_bones[d_leg >= 0.14].abs().max()) == 0.0
    plain_idx, plain_w = sparse_weights(d, 3, 0.08)
    near = d_leg <= 0.08
    torch.testing.assert_close(w[near, :3], plain_w[near])
    assert (idx[near, :3] == plain_idx[near]).all() and float(w[near, 3].abs().max()) == 0.0


def test_skirt_weights_disabled_are_plain_weights():
    pts = torch.tensor([[0.2, 0.1, 0.7], [0.0, 0.0, 1.2]])
    d, _, (idx, w) = _skirt(pts, inner=0.0, outer=0.0)
    plain_idx, plain_w = sparse_weights(d, 3, 0.08)
    assert (idx[:, :3] == plain_idx).all()
    torch.testing.assert_close(w[:, :3], plain_w)
    assert float(w[:, 3].abs().max()) == 0.0
