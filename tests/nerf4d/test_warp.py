import numpy as np
import torch

from smaga.io.subject import Poses
from smaga.nerf4d.warp import SkeletonWarp


def _poses(T=4):
    rot = np.zeros((T, 3, 3), np.float32)
    rot[:, 0, 2] = np.linspace(0, 1.2, T)  # the whole chain turns about z
    rot[:, 1, 0] = np.linspace(0, 0.8, T)  # the middle joint bends
    transl = np.stack([np.linspace(0, 0.3, T), np.zeros(T), np.zeros(T)], 1).astype(np.float32)
    return Poses(["a", "b", "c"], np.array([-1, 0, 1]), np.array([[0, 0, 1.0], [0, 0, 1.4], [0, 0, 1.8]], np.float32),
                 rot, transl)


def test_canonical_frame_is_the_identity():
    warp = SkeletonWarp(_poses(), [0, 1, 2, 3], k=3, sigma=0.05)
    x = torch.rand(50, 3) + torch.tensor([0.0, 0.0, 0.8])
    torch.testing.assert_close(warp.forward(x, 0), x, atol=1e-5, rtol=0)
    torch.testing.assert_close(warp.canonicalise(x[None], torch.tensor([0]))[0], x, atol=1e-5, rtol=0)


def test_forward_then_backward_returns_rigid_points():
    warp = SkeletonWarp(_poses(), [0, 1, 2, 3], k=3, sigma=0.03)
    # points hugging the middle of each bone move rigidly with it, so the round trip must be exact
    x = torch.tensor([[0.02, 0.0, 1.2], [0.0, 0.02, 1.6], [-0.02, 0.0, 1.15]])
    for v in (1, 2, 3):
        xt = warp.forward(x, v)
        assert (xt - x).norm(dim=1).min() > 0.05  # the pose really moved them
        back = warp.canonicalise(xt[None], torch.tensor([v]))[0]
        torch.testing.assert_close(back, x, atol=1e-4, rtol=0)


def test_frames_are_a_subset_in_order():
    warp = SkeletonWarp(_poses(), [2, 3], k=3, sigma=0.05)
    assert warp.n_views == 2
    full = SkeletonWarp(_poses(), [0, 1, 2, 3], k=3, sigma=0.05)
    # relative to frame 2 as canonical: M of view 1 maps frame 2 to frame 3
    rel = full.M[3] @ torch.linalg.inv(full.M[2])
    torch.testing.assert_close(warp.M[1], rel, atol=1e-5, rtol=0)
