"""`smaga bench warp`: ground-truth vertices carried by a 4D NeRF's warp, against a closed-form motion."""

import shutil

import numpy as np
import pytest
import torch

from smaga.bench.warp import carry, fit_residual, run
from smaga.config import compose
from smaga.errors import SmagaError
from smaga.io.subject import Poses
from smaga.nerf4d.model import FieldSpec, NeRF4D
from smaga.nerf4d.train import Views
from smaga.nerf4d.warp import SkeletonWarp

T = 12


def _still_skeleton() -> SkeletonWarp:
    poses = Poses(["a", "b", "c"], np.array([-1, 0, 1]), np.array([[0, 0, 0.6], [0, 0, 1.0], [0, 0, 1.4]], np.float32),
                  np.zeros((T, 3, 3), np.float32), np.zeros((T, 3), np.float32))
    return SkeletonWarp(poses, list(range(T)), k=3, sigma=0.05)  # the identity at every frame


def _swinging_vertices() -> tuple[np.ndarray, np.ndarray]:
    """[T, n, 3] points on a hem that swings sideways by 0.1 sin(t) m, and the swing [T, 3]."""
    rng = np.random.default_rng(0)
    rest = rng.uniform([-0.3, -0.3, 0.4], [0.3, 0.3, 0.8], (200, 3))
    swing = np.stack([0.1 * np.sin(np.linspace(0, np.pi, T)), np.zeros(T), np.zeros(T)], 1)
    return (rest[None] + swing[:, None]).astype(np.float32), swing


def _views() -> Views:
    origins = torch.tensor([0.0, -5.0, 1.0]).expand(T, 3)
    return Views([None] * T, torch.arange(T), torch.zeros(T, 1, 1, 3), torch.zeros(T, 1, 1), origins,
                 torch.zeros(T, 1, 3))


def test_the_skeleton_row_is_the_swing_and_a_fitted_residual_removes_it():
    model = NeRF4D(FieldSpec([8], 2, 8, T, 8), np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.0]), n_times=T)
    verts, swing = _swinging_vertices()
    c = carry(model, _still_skeleton(), _views(), verts, list(range(T)), list(range(1, T)))
    # the identity skeleton leaves each vertex its swing: the target offset is minus the swing, exactly
    want = -np.repeat(swing[1:], verts.shape[1], 0)
    np.testing.assert_allclose(c.target.numpy(), want, atol=1e-5)
    assert float(c.offset.abs().max()) == 0.0  # an untrained residual is zero
    torch.testing.assert_close(c.eye_sk, torch.tensor([0.0, -5.0, 1.0]).expand_as(c.eye_sk))
    fitted = fit_residual(model, c.x_sk, c.eye_sk, c.times, c.target, w_tv=1.0, w_time=1.0, iterations=300, lr=0.02)
    with torch.no_grad():
        err = (fitted.offset(c.x_sk, c.times) - c.target).norm(dim=-1)
    assert float(err.median()) < 0.1 * float(c.target.norm(dim=-1).median())
    assert float(model.deform.volume.detach().abs().max()) == 0.0  # the checkpoint's own residual is left alone


def test_run_checks_its_arguments_and_needs_ground_truth(tmp_path, ball_subject):
    shutil.copytree(ball_subject, tmp_path / "data" / "prepared" / "ball")
    cfg = compose(["profile=tiny", f"paths.root={tmp_path}", "subject.name=ball"])
    with pytest.raises(SmagaError, match="--stride and --iterations must be positive"):
        run(cfg, stride=0, iterations=10)
    with pytest.raises(SmagaError, match="checkpoint.pt: 4D NeRF checkpoint not found"):
        run(cfg, stride=3, iterations=10)
    shutil.rmtree(tmp_path / "data" / "prepared" / "ball" / "gt")
    with pytest.raises(SmagaError, match="gt: bench warp needs a synthetic subject's ground truth"):
        run(cfg, stride=3, iterations=10)
