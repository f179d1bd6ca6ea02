"""What the two user-data sources (a video file, an image folder) share: one camera, user poses, clean plates."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from smaga.errors import SmagaError
from smaga.extract.config import ExtractConfig
from smaga.extract.core import FrameSource, RawSubject, assemble, holdout_split, select_frames
from smaga.extract.smpl import user_cameras
from smaga.extract.takes import read_takes, takes_frames, takes_splits
from smaga.io.subject import Camera


def default_camera(cfg: ExtractConfig, width: int, height: int) -> Camera:
    """A camera on -Y looking along +Y at the subject (world z up, the body faces -Y): OpenCV convention."""
    f = 0.5 * width / np.tan(np.radians(cfg.fov_deg) / 2)
    K = np.array([[f, 0, width / 2], [0, f, height / 2], [0, 0, 1.0]])
    R = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # rows: camera x = world x, y = -z (down), z = +y
    eye = np.array([0.0, -cfg.camera_distance, cfg.camera_height])
    w2c = np.eye(4)
    w2c[:3, :3], w2c[:3, 3] = R, -R @ eye
    return Camera(K=K, w2c=w2c, width=width, height=height)


def plate_indices(cfg: ExtractConfig, n: int) -> list[int]:
    """Input frames that show the empty scene (mask.background_frames = [start, end))."""
    bf = cfg.mask.background_frames
    if cfg.mask.method != "clean_plate" or cfg.mask.background or not bf:
        return []
    if len(bf) != 2 or not 0 <= bf[0] < bf[1] <= n:
        raise SmagaError(f"extract.mask.background_frames={list(bf)}: need [start, end) within the input's "
                         f"{n} frames")
    return list(range(bf[0], bf[1]))


def monocular_subject(cfg: ExtractConfig, n_input: int, size: tuple[int, int], fps: float,
                      image: Callable[[int], FrameSource], meta: dict) -> RawSubject:
    """One camera (cam00), frames selected by start/end/stride/max_frames, trailing holdout as test_pose."""
    if cfg.split not in ("default", "custom"):
        raise SmagaError(f"extract.split='{cfg.split}': {cfg.source} input has no named split presets "
                         f"(use default)")
    if cfg.camera:
        raise SmagaError(f"extract.camera='{cfg.camera}': only dress4d has several cameras to choose from")
    takes = read_takes(Path(cfg.takes), n_input, cfg) if cfg.takes else None
    if takes is None:
        train, test_pose = holdout_split(select_frames(cfg, n_input), cfg.holdout)
    else:
        train, test_pose = (takes_frames(takes, s) for s in ("train", "test_pose"))
    images, _, index, splits, _ = assemble(0, [], train, test_pose, 1, lambda _c, i: image(i), None)
    if takes is not None:
        splits = takes_splits(takes, index)
    cam, cam_kind = default_camera(cfg, *size), "default (extract.fov_deg, camera_distance, camera_height)"
    given = user_cameras(Path(cfg.poses.file), index, n_input) if cfg.poses.file else None
    if given is not None:
        cam = Camera(K=given[0], w2c=given[1], width=size[0], height=size[1], K_frames=given[2])
        cam_kind = "user (pose file)" + (", intrinsics per frame" if given[2] is not None else "")
    plates = [image(i) for i in plate_indices(cfg, n_input)]
    return RawSubject({"cam00": cam}, images, None, index, n_input, splits, fps, None, plates,
                      {**meta, "camera": cam_kind})
