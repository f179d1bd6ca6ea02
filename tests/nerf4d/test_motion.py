"""The motion-driven residual: root motion features and an offset linear in them."""


import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from smaga.cli import run_stage
from smaga.config import compose
from smaga.errors import SmagaError
from smaga.io.subject import Poses
from smaga.nerf4d.field import MotionOffset, OffsetVolume
from smaga.nerf4d.hull import Grid
from smaga.nerf4d.model import FieldSpec, NeRF4D, load_checkpoint, save_checkpoint
from smaga.nerf4d.motion import motion_features, moving_average, n_features, root_velocities
from smaga.nerf4d.stage import field_spec
from smaga.nerf4d.train import param_groups
from smaga.nerf4d.warp import SkeletonWarp
from tests.nerf4d.ball import distill_and_bench_warp, make_spinning_ball


def test_root_velocities_of_a_uniform_screw_motion_are_exact():
    """A root turning at a constant rate about z while moving along a straight line: in its own frame the
    angular velocity is (0, 0, w) and the linear velocity is R^T c, at every frame, ends included."""
    w, c, n = 0.1, np.array([0.03, -0.01, 0.002]), 7
    R = Rotation.from_rotvec(np.outer(np.arange(n) * w, [0, 0, 1.0])).as_matrix()
    p = np.arange(n)[:, None] * c
    vel = root_velocities(R, p, [n])
    np.testing.assert_allclose(vel[:, 3:], np.tile([0, 0, w], (n, 1)), atol=1e-12)
    np.testing.assert_allclose(vel[:, :3], np.einsum("fji,j->fi", R, c), atol=1e-12)


def test_sequences_never_difference_across_their_boundary():
    p = np.concatenate([np.arange(4)[:, None] * [0.1, 0, 0], 5.0 + np.arange(3)[:, None] * [0, 0.2, 0]])
    vel = root_velocities(np.tile(np.eye(3), (7, 1, 1)), p, [4, 3])
    np.testing.assert_allclose(vel[:4, :3], np.tile([0.1, 0, 0], (4, 1)), atol=1e-12)
    np.testing.assert_allclose(vel[4:, :3], np.tile([0, 0.2, 0], (3, 1)), atol=1e-12)
    with pytest.raises(AssertionError, match="do not add up"):
        root_velocities(np.tile(np.eye(3), (7, 1, 1)), p, [4, 4])


def test_moving_average_closed_form_and_reset():
    """A step from 0 to 1 after the first frame: e_n = 1 - (1 - 1/tau)^n; the next sequence starts afresh."""
    tau = 4.0
    x = np.concatenate([np.zeros(1), np.ones(9), np.full(5, 3.0)])[:, None]
    e = moving_average(x, tau, [10, 5])
    np.testing.assert_allclose(e[:10, 0], 1 - (1 - 1 / tau) ** np.arange(10), atol=1e-12)
    np.testing.assert_allclose(e[10:, 0], 3.0)  # started at its first value: a constant stays constant


def _poses(T: int) -> Poses:
    """One bone chain whose root sways along x, turns back and forth about z and rocks about x."""
    t = np.arange(T)
    rot = np.zeros((T, 2, 3), np.float32)
    rot[:, 0, 2] = 0.4 * np.sin(0.3 * t)
    rot[:, 0, 0] = 0.2 * np.sin(0.25 * t)
    transl = np.stack([0.1 * np.sin(0.2 * t), 0.01 * t, np.zeros(T)], 1).astype(np.float32)
    return Poses(["a", "b"], np.array([-1, 0]), np.array([[0, 0, 1.0], [0, 0, 1.5]], np.float32), rot, transl)


def test_features_follow_the_poses_and_vanish_at_the_canonical_frame():
    T, taus = 12, [3.0]
    warp = SkeletonWarp(_poses(T), list(range(T)), k=2, sigma=0.05)
    z = motion_features(warp, [T], taus).double().numpy()
    assert z.shape == (T, n_features(taus)) == (T, 15)
    np.testing.assert_allclose(z[0], 0.0, atol=1e-6)
    # independent oracle from the poses themselves: world velocity by central differences of the translation,
    # rotated into the root's frame at t and back out by its canonical rotation (canonical space)
    poses = _poses(T)
    Rw = Rotation.from_rotvec(poses.rotations[:, 0].astype(np.float64)).as_matrix()
    p = poses.transl.astype(np.float64)
    v = np.stack([Rw[0] @ Rw[t].T @ (p[min(t + 1, T - 1)] - p[max(t - 1, 0)]) / (min(t + 1, T - 1) - max(t - 1, 0))
                  for t in range(T)])
    g = np.einsum("tij,j->ti", Rw[0] @ Rw.transpose(0, 2, 1), [0, 0, -1.0])
    for cols, raw in ((slice(0, 3), v), (slice(12, 15), g)):
        ref = raw - raw[0]
        std = ref.std(0)
        ok = std > 1e-8
        np.testing.assert_allclose(z[:, cols][:, ok], (ref / np.where(ok, std, 1))[:, ok], atol=1e-4)
        np.testing.assert_allclose(z[:, cols][:, ~ok], 0.0)
    np.testing.assert_allclose(z.std(0)[z.std(0) > 0], 1.0, atol=1e-5)


def test_motion_offset_is_linear_in_the_features():
    """Trilinear interpolation reproduces fields linear in x: with B_k(x) = A_k x + b_k on the grid the offset
    is sum_k z_k (A_k x + b_k) exactly, anywhere in the box."""
    K, R = 4, 5
    gen = torch.Generator().manual_seed(0)
    A, b = torch.randn(K, 3, 3, generator=gen), torch.randn(K, 3, generator=gen)
    lin = torch.linspace(-1, 1, R)
    zz, yy, xx = torch.meshgrid(lin, lin, lin, indexing="ij")
    pts = torch.stack([xx, yy, zz], -1)  # [D, H, W, 3] with (W, H, D) = (x, y, z)
    field = torch.einsum("kcj,dhwj->kcdhw", A, pts) + b[:, :, None, None, None]  # [K, 3, D, H, W]
    mo = MotionOffset(R, K)
    with torch.no_grad():
        mo.volume.copy_(field.reshape(1, 3 * K, R, R, R))
    x, z = torch.rand(200, 3, generator=gen) * 2 - 1, torch.randn(200, K, generator=gen)
    ref = torch.einsum("nk,nkc->nc", z, torch.einsum("kcj,nj->nkc", A, x) + b[None])
    torch.testing.assert_close(mo(x, z), ref, atol=1e-5, rtol=1e-5)
    assert float(mo.time_smoothness().detach()) == 0.0 and float(mo.tv().detach()) > 0


def test_checkpoint_keeps_the_features_and_a_free_residual_has_none(tmp_path):
    grid, occ = Grid(lo=np.zeros(3), voxel=0.1, shape=(2, 2, 2)), torch.ones(2, 2, 2, dtype=torch.bool)
    spec = FieldSpec([8], 4, 16, 4, 4, residual="motion", motion_taus=[2.0, 5.0])
    model = NeRF4D(spec, np.zeros(3), np.ones(3), n_times=6)
    z = torch.randn(6, n_features([2.0, 5.0]))
    z[0] = 0
    model.set_motion(z)
    with torch.no_grad():
        model.deform.volume.normal_(0.0, 0.1)
    save_checkpoint(tmp_path / "m.pt", model, grid, occ, {})
    back = load_checkpoint(tmp_path / "m.pt")[0]
    x, views = torch.rand(50, 3), torch.randint(0, 6, (50,))
    torch.testing.assert_close(back.offset(x, views), model.offset(x, views))
    assert back.offset(x, torch.zeros(50, dtype=torch.long)).abs().max() == 0  # the canonical frame
    save_checkpoint(tmp_path / "f.pt", NeRF4D(FieldSpec([8], 4, 16, 4, 4), np.zeros(3), np.ones(3), 6), grid, occ, {})
    free = load_checkpoint(tmp_path / "f.pt")[0]
    assert free.spec.motion_taus == [] and isinstance(free.deform, OffsetVolume) and not hasattr(free, "motion")
    assert field_spec(compose(["nerf4d.residual=motion"])).motion_taus == [3.0, 8.0, 20.0]
    assert field_spec(compose([])).motion_taus == []
    with pytest.raises(SmagaError, match=r"nerf4d.motion_taus=\[0.5\]: moving averages need at least 1 frame"):
        field_spec(compose(["nerf4d.residual=motion", "nerf4d.motion_taus=[0.5]"]))


def test_the_motion_volume_learns_at_lr_over_k_and_every_parameter_once():
    motion = NeRF4D(FieldSpec([8], 4, 16, 4, 4, residual="motion", motion_taus=[2.0]), np.zeros(3), np.ones(3), 6)
    groups = param_groups(motion, 0.02)
    assert [g["base_lr"] for g in groups] == [0.02, 0.02 / n_features([2.0])] == [g["lr"] for g in groups]
    assert groups[1]["params"] == [motion.deform.volume]
    ids = [id(p) for g in groups for p in g["params"]]
    assert sorted(ids) == sorted(id(p) for p in motion.parameters()) and len(set(ids)) == len(ids)
    free = NeRF4D(FieldSpec([8], 4, 16, 4, 4), np.zeros(3), np.ones(3), 6)
    assert [len(g["params"]) for g in param_groups(free, 0.02)] == [len(list(free.parameters()))]


def test_motion_residual_end_to_end(tmp_path, capsys):
    """Training, distill and `smaga bench warp` go through the motion residual; the features land in the
    checkpoint, zero at the canonical frame."""
    subject = make_spinning_ball(tmp_path)
    cfg = compose([f"paths.root={tmp_path}", "subject.name=ball", "profile=tiny", "nerf4d.residual=motion",
                   "nerf4d.w_deform=0.1"])
    run_stage("nerf4d", cfg)
    model = load_checkpoint(tmp_path / "models" / "nerf4d" / "ball" / "checkpoint.pt")[0]
    assert model.spec.motion_taus == [3.0, 8.0, 20.0] and model.motion[0].abs().max() == 0
    assert model.motion.abs().max() > 0 and model.deform.volume.abs().max() > 0  # it trained
    distill_and_bench_warp(tmp_path, subject, cfg, capsys, iterations=50)
