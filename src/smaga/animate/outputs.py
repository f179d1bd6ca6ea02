"""What an animation writes per method, streamed frame by frame (memory flat in the number of frames).

    <out>/<method>/ply/<k:05d>.ply    the deformed Gaussians of frame k, standard 3DGS layout (smaga.io.ply)
    <out>/<method>/trajectories.npz   means [T, N, 3] float32 (SMAD's graph nodes are its Gaussians), frames [T]
                                      (motion frame index), fps, rest_frames
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from smaga.animate.methods import Splats
from smaga.io.ply import write_ply


class TrajectoryWriter:
    """An .npz whose `means` member is written one frame at a time (zip64, so any length fits)."""

    def __init__(self, path: Path, n_frames: int, fps: float, rest_frames: int) -> None:
        self.path, self.n_frames, self.fps, self.rest_frames = path, n_frames, fps, rest_frames
        self._zip = zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED, allowZip64=True)
        self._member = None
        self._written = 0

    def write(self, means: np.ndarray) -> None:
        means = np.ascontiguousarray(means, dtype="<f4")
        if self._member is None:
            self._shape = (self.n_frames, *means.shape)
            self._member = self._zip.open("means.npy", "w", force_zip64=True)
            np.lib.format.write_array_header_1_0(self._member, {"descr": "<f4", "fortran_order": False,
                                                                "shape": self._shape})
        assert means.shape == self._shape[1:], f"frame {self._written}: means {means.shape} != {self._shape[1:]}"
        self._member.write(means.tobytes())
        self._written += 1

    def close(self) -> None:
        assert self._member is not None and self._written == self.n_frames, (self._written, self.n_frames)
        self._member.close()
        for name, arr in (("frames", np.arange(self.n_frames, dtype=np.int64)), ("fps", np.float64(self.fps)),
                          ("rest_frames", np.int64(self.rest_frames))):
            with self._zip.open(f"{name}.npy", "w") as f:
                np.lib.format.write_array(f, np.asarray(arr), allow_pickle=False)
        self._zip.close()


class MethodOutputs:
    """The per-frame files of one method under `folder`."""

    def __init__(self, folder: Path, n_frames: int, fps: float, rest_frames: int, ply: bool, y_up: bool) -> None:
        self.folder, self.ply, self.y_up = folder, ply, y_up
        folder.mkdir(parents=True)
        if ply:
            (folder / "ply").mkdir()
        self.trajectories = TrajectoryWriter(folder / "trajectories.npz", n_frames, fps, rest_frames)

    def write(self, k: int, splats: Splats) -> None:
        self.trajectories.write(splats.means.detach().cpu().numpy())
        if self.ply:
            write_ply(self.folder / "ply" / f"{k:05d}.ply", splats.to_ply(self.y_up))

    def close(self) -> None:
        self.trajectories.close()
