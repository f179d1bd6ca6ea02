"""`smaga experiment warp`: ground-truth vertices carried by a 4D NeRF's warp, against a closed-form motion; its
flags and errors."""

import shutil

import numpy as np
import pytest
import torch

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.experiments.warp import Config, carry, fit_residual, main, parse_args, run
from smaga.nerf4d import FieldSpec, NeRF4D
from tests.helpers.warp_scene import T, still_skeleton, swinging_vertices, views

def test_the_skeleton_row_is_the_swing_and_a_fitted_residual_removes_it():
    model = NeRF4D(FieldSpec([8], 2, 8, T, 8), np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.0]), n_times=T)
    verts, swing = swinging_vertices()
    c = carry(model, still_skeleton(), views(), verts, list(range(T)), list(range(1, T)))
    # the identity skeleton leaves each vertex its swing: the target offset is minus the swing, exactly
    want = -np.repeat(swing[1:], verts.shape[1], 0)
    np.testing.assert_allclose(c.target.numpy(), want, atol=1e-5)
    assert float(c.offset.abs().max()) == 0.0  # an untrained residual is zero
    fitted = fit_residual(model, c.x_sk, c.times, c.target, w_tv=1.0, w_time=1.0, iterations=300, lr=0.02)
    with torch.no_grad():
        err = (fitted.offset(c.x_sk, c.times) - c.target).norm(dim=-1)
    assert float(err.median()) < 0.1 * float(c.target.norm(dim=-1).median())
    assert float(model.deform.volume.detach().abs().max()) == 0.0  # the checkpoint's own residual is left alone


def test_flags_parse_into_the_config():
    assert parse_args([]) == Config()
    exp = parse_args(["--stride", "3", "--iterations", "7", "--threads", "1", "--json", "subject=dress", "a.b=1"])
    assert exp == Config(stride=3, iterations=7, threads=1, json=True, overrides=["subject=dress", "a.b=1"])


def test_run_checks_its_arguments_and_needs_ground_truth(tmp_path, ball_subject):
    shutil.copytree(ball_subject, tmp_path / "data" / "prepared" / "ball")
    overrides = ["profile=tiny", f"paths.root={tmp_path}", "subject.name=ball"]
    cfg = compose(overrides)
    with pytest.raises(SmagaError, match="experiment warp: --stride and --iterations must be positive"):
        run(cfg, Config(stride=0, iterations=10))
    with pytest.raises(SmagaError, match="experiment warp: --threads must be positive"):
        main(["--threads", "0", *overrides])
    with pytest.raises(SmagaError, match="checkpoint.pt: 4D NeRF checkpoint not found"):
        run(cfg, Config(stride=3, iterations=10))
    shutil.rmtree(tmp_path / "data" / "prepared" / "ball" / "gt")
    with pytest.raises(SmagaError, match="gt: experiment warp needs a synthetic subject's ground truth"):
        run(cfg, Config(stride=3, iterations=10))
