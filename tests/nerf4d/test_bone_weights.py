import numpy as np
import pytest
import torch

from smaga.body.bone_weights import bone_distances, bone_segments, bone_weights, sparse_weights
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
