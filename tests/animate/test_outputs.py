"""The files an animation writes: .ply frames any 3DGS reader takes, streamed trajectories, the mp4."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from smaga.animate.methods import SH_C0, Z_UP_TO_Y_UP, Splats
from smaga.animate.outputs import TrajectoryWriter
from smaga.body.rotations import quat_to_matrix
from smaga.errors import SmagaError
from smaga.io.ply import read_ply, write_ply
from smaga.io.video import LABEL_HEIGHT, VideoWriter, labelled_row, read_video


def _random_splats(n: int = 50, seed: int = 0) -> tuple[Splats, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    quats = torch.nn.functional.normalize(torch.randn(n, 4, generator=g, dtype=torch.float64), dim=-1)
    scales = torch.rand(n, 3, generator=g, dtype=torch.float64) * 0.05 + 0.005
    R = quat_to_matrix(quats)
    cov = R @ torch.diag_embed(scales**2) @ R.transpose(-1, -2)
    s = Splats(means=torch.randn(n, 3, generator=g), opacities=torch.rand(n, generator=g) * 0.98 + 0.01,
               colours=torch.rand(n, 3, generator=g), covars=cov)
    return s, cov


def _covariance(quats: np.ndarray, log_scales: np.ndarray) -> np.ndarray:
    R = quat_to_matrix(torch.as_tensor(quats, dtype=torch.float64)).numpy()
    S2 = np.exp(2 * np.asarray(log_scales, np.float64))
    return R @ (S2[:, :, None] * np.swapaxes(R, -1, -2))


def test_a_covariance_becomes_quats_and_scales_that_rebuild_it():
    s, cov = _random_splats()
    ply = s.to_ply()
    np.testing.assert_allclose(_covariance(ply.quats, ply.log_scales), cov.numpy(), atol=1e-8)
    np.testing.assert_allclose(SH_C0 * ply.sh_dc + 0.5, s.colours.numpy(), atol=1e-6)
    np.testing.assert_allclose(1 / (1 + np.exp(-ply.opacity_logits)), s.opacities.numpy(), atol=1e-6)


def test_y_up_rotates_means_and_covariances_alike():
    s, cov = _random_splats(seed=1)
    z, y = s.to_ply(), s.to_ply(y_up=True)
    np.testing.assert_allclose(y.means, z.means @ Z_UP_TO_Y_UP.T, atol=1e-6)
    np.testing.assert_allclose(y.means[:, 1], z.means[:, 2], atol=1e-6)  # up is +y
    R = Z_UP_TO_Y_UP
    np.testing.assert_allclose(_covariance(y.quats, y.log_scales), R @ cov.numpy() @ R.T, atol=1e-8)


def test_ply_frames_read_back_with_plyfile(tmp_path):
    import plyfile  # a peer reader (pyproject [dev])
    s, _ = _random_splats()
    write_ply(tmp_path / "f.ply", s.to_ply())
    v = plyfile.PlyData.read(str(tmp_path / "f.ply"))["vertex"]
    names = [p.name for p in v.properties]
    assert names[:3] == ["x", "y", "z"] and {"f_dc_0", "opacity", "scale_2", "rot_3"} <= set(names)
    np.testing.assert_allclose(np.stack([v["x"], v["y"], v["z"]], 1), s.means.numpy(), atol=1e-6)
    np.testing.assert_array_equal(read_ply(tmp_path / "f.ply").means, np.stack([v["x"], v["y"], v["z"]], 1))


def test_trajectories_stream_into_an_npz_numpy_reads(tmp_path):
    frames = np.random.default_rng(0).normal(size=(7, 20, 3)).astype(np.float32)
    w = TrajectoryWriter(tmp_path / "t.npz", 7, 30.0, 2)
    for f in frames:
        w.write(f)
    w.close()
    with np.load(tmp_path / "t.npz", allow_pickle=False) as z:
        np.testing.assert_array_equal(z["means"], frames)
        np.testing.assert_array_equal(z["frames"], np.arange(7))
        assert float(z["fps"]) == 30.0 and int(z["rest_frames"]) == 2


def test_a_short_trajectory_is_refused(tmp_path):
    w = TrajectoryWriter(tmp_path / "t.npz", 3, 30.0, 0)
    w.write(np.zeros((4, 3)))
    with pytest.raises(AssertionError):
        w.close()


def test_the_video_decodes_with_its_frame_count_and_size(tmp_path):
    rng = np.random.default_rng(0)
    with VideoWriter(tmp_path / "v.mp4", 30.0) as v:
        for _ in range(9):
            v.write(labelled_row([rng.random((32, 24, 3)), rng.random((32, 24, 3))], ["a", "b"]))
    assert read_video(tmp_path / "v.mp4") == (9, (48, 32 + LABEL_HEIGHT))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]


def test_a_failed_video_leaves_no_file(tmp_path):
    with pytest.raises(SmagaError, match="frame 1 is 8x8"):
        with VideoWriter(tmp_path / "v.mp4", 30.0) as v:
            v.write(np.zeros((16, 16, 3)))
            v.write(np.zeros((8, 8, 3)))
    assert list(tmp_path.iterdir()) == []
