"""PeopleSnapshot as InstantAvatar's `scripts/peoplesnapshot/preprocess_PeopleSnapshot.py` writes it.

    cameras.npz   intrinsic [3,3], extrinsic [4,4] world-to-camera (OpenCV), height, width
    images/image_<i:04d>.png      undistorted frames
    masks/mask_<i:04d>.npy        uint8 0/1 person masks (PNG masks are read too)
    poses.npz     betas [10] or [1,10], thetas [N,72] (or global_orient [N,3] + body_pose [N,69]), transl [N,3]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smaga.errors import SmagaError
from smaga.extract.config import ExtractConfig
from smaga.extract.core import (RawSubject, SmplParams, assemble, file_source, holdout_split, load_npz,
                                mask_source, need_keys, require_default_selection, select_frames)
from smaga.extract.smpl import smpl_from_arrays
from smaga.io.subject import Camera

# InstantAvatar's confs/dataset/peoplesnapshot/<subject>.yaml: (train start, end, skip), (test ...), end inclusive
INSTANT_AVATAR = {
    "male-3-casual": ((0, 455, 4), (456, 675, 4)),
    "male-4-casual": ((0, 659, 6), (660, 872, 6)),
    "female-3-casual": ((0, 445, 4), (446, 647, 4)),
    "female-4-casual": ((0, 335, 4), (335, 523, 4)),
}
FPS = 30.0


def _frames(cfg: ExtractConfig, root: Path, n: int) -> tuple[list[int], list[int], str]:
    preset = "instant_avatar" if cfg.split == "default" else cfg.split
    if preset == "custom":
        return (*holdout_split(select_frames(cfg, n), cfg.holdout), preset)
    if preset != "instant_avatar":
        raise SmagaError(f"extract.split='{cfg.split}': unknown PeopleSnapshot preset; known: instant_avatar, custom")
    if root.name not in INSTANT_AVATAR:
        raise SmagaError(f"{root}: no instant_avatar split for subject '{root.name}' (known: "
                         f"{sorted(INSTANT_AVATAR)}); use extract.split=custom")
    require_default_selection(cfg, preset)
    (a, b, s), (c, d, u) = INSTANT_AVATAR[root.name]
    if d >= n:
        raise SmagaError(f"{root / 'images'}: {n} frames, the instant_avatar split of {root.name} needs {d + 1}")
    return list(range(a, b + 1, s)), list(range(c, d + 1, u)), preset


def read(cfg: ExtractConfig) -> RawSubject:
    root = Path(cfg.input)
    if not root.is_dir():
        raise SmagaError(f"{root}: PeopleSnapshot folder not found")
    if not (root / "cameras.npz").is_file():
        raise SmagaError(f"{root / 'cameras.npz'}: missing; {root} is not an InstantAvatar PeopleSnapshot layout")
    if cfg.camera:
        raise SmagaError(f"extract.camera='{cfg.camera}': PeopleSnapshot has one camera")
    cam = load_npz(root / "cameras.npz", "camera file")
    need_keys(cam, ("intrinsic", "extrinsic", "height", "width"), str(root / "cameras.npz"))
    if cam["intrinsic"].shape != (3, 3) or cam["extrinsic"].shape not in ((4, 4), (3, 4)):
        raise SmagaError(f"{root / 'cameras.npz'}: wrong camera count or shape: intrinsic {cam['intrinsic'].shape}, "
                         f"extrinsic {cam['extrinsic'].shape} (one camera: [3,3] and [4,4])")
    w2c = np.eye(4)
    w2c[:3] = cam["extrinsic"][:3]
    camera = Camera(K=cam["intrinsic"].astype(np.float64), w2c=w2c, width=int(cam["width"]), height=int(cam["height"]))
    images = sorted((root / "images").glob("image_*.png")) if (root / "images").is_dir() else []
    if not images:
        raise SmagaError(f"{root / 'images'}: no image_<i:04d>.png frames")
    n = len(images)
    smpl_all = smpl_from_arrays(load_npz(root / "poses.npz", "SMPL pose file"), str(root / "poses.npz"))
    if smpl_all.global_orient.shape[0] != n:
        raise SmagaError(f"{root / 'poses.npz'}: {smpl_all.global_orient.shape[0]} pose rows but {n} frames in "
                         f"{root / 'images'} (frame/pose count mismatch)")
    train, test_pose, preset = _frames(cfg, root, n)

    def mask(_c: int, i: int):
        return mask_source(root / "masks" / f"mask_{i:04d}.npy", root / "masks" / f"mask_{i:04d}.png")

    imgs, masks, index, splits, _ = assemble(0, [], train, test_pose, 1, lambda _c, i: file_source(images[i]), mask)
    r = np.asarray(index)
    smpl = SmplParams(smpl_all.global_orient[r], smpl_all.body_pose[r], smpl_all.transl[r], smpl_all.betas,
                      source=smpl_all.source)
    meta = {"source": "people_snapshot", "input": str(root), "split_preset": preset}
    return RawSubject({"cam00": camera}, imgs, masks, index, n, splits, FPS, smpl, [], meta)
