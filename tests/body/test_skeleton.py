import math

import pytest
import torch

from smaga.body.skeleton import forward_kinematics, skin


def _rx(deg: float) -> torch.Tensor:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return torch.tensor([[1.0, 0, 0], [0, c, -s], [0, s, c]], dtype=torch.float64)


@pytest.fixture
def chain():
    """A vertical 2-bone chain: joints at z = 1, 2, 3; each joint turns +90 degrees about x; root moves +x."""
    parents = [-1, 0, 1]
    rest = torch.tensor([[0.0, 0, 1], [0, 0, 2], [0, 0, 3]], dtype=torch.float64)
    rot = torch.stack([_rx(90), _rx(90), torch.eye(3, dtype=torch.float64)])[None]
    transl = torch.tensor([[1.0, 0, 0]], dtype=torch.float64)
    return parents, rest, rot, transl


def test_fk_two_bone_chain_by_hand(chain):
    joints, G = forward_kinematics(*chain)
    # joint 0 only translates; the first bone (+z) turns to -y, the second bone then turns twice: to -z.
    expected = torch.tensor([[1.0, 0, 1], [1, -1, 1], [1, -1, 0]], dtype=torch.float64)
    torch.testing.assert_close(joints[0], expected, atol=1e-12, rtol=0)
    assert G.shape == (1, 3, 4, 4)
    # G maps each rest joint onto its posed position.
    rest_h = torch.cat([chain[1], torch.ones(3, 1, dtype=torch.float64)], 1)
    torch.testing.assert_close((G[0] @ rest_h[:, :, None])[:, :3, 0], expected, atol=1e-12, rtol=0)


def test_skin_blends_the_two_bones_by_hand(chain):
    _, G = forward_kinematics(*chain)
    verts = torch.tensor([[0.0, 0, 1.5], [0, 0, 2.5], [0, 0, 2.5]], dtype=torch.float64)
    weights = torch.tensor([[1.0, 0, 0], [0, 1, 0], [0.5, 0.5, 0]], dtype=torch.float64)
    out = skin(verts, weights, G)[0]
    # bone 0: (1,0,1) + Rx90 (0,0,0.5); bone 1: (1,-1,1) + Rx180 (0,0,0.5); vertex 2 averages bone 0's and bone 1's
    # images of (0,0,2.5): (1,-1.5,1) and (1,-1,0.5).
    expected = torch.tensor([[1.0, -0.5, 1], [1, -1, 0.5], [1, -1.25, 0.75]], dtype=torch.float64)
    torch.testing.assert_close(out, expected, atol=1e-12, rtol=0)


def test_identity_pose_is_rest(chain):
    parents, rest, rot, _ = chain
    T = 20  # more than one skinning chunk
    eye = torch.eye(3, dtype=torch.float64).expand(T, 3, 3, 3)
    joints, G = forward_kinematics(parents, rest, eye, torch.zeros(T, 3, dtype=torch.float64))
    torch.testing.assert_close(G, torch.eye(4, dtype=torch.float64).expand(T, 3, 4, 4))
    v = torch.rand(7, 3, dtype=torch.float64)
    w = torch.softmax(torch.rand(7, 3, dtype=torch.float64), 1)
    torch.testing.assert_close(skin(v, w, G), v.expand(T, 7, 3))


def test_bad_shapes_and_parents_are_named(chain):
    parents, rest, rot, transl = chain
    with pytest.raises(AssertionError, match=r"local_rot \(1, 2, 3, 3\)"):
        forward_kinematics(parents, rest, rot[:, :2], transl)
    with pytest.raises(AssertionError, match="precede"):
        forward_kinematics([-1, 2, 0], rest, rot, transl)
    with pytest.raises(AssertionError, match="weights"):
        skin(torch.zeros(4, 3), torch.zeros(5, 3), forward_kinematics(*chain)[1])
