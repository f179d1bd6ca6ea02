"""4D-Dress, one take (`<subject>/<Inner|Outer>/<Take*>`) in the layout of the dataset's `dataset/README.md`.

    Capture/cameras.pkl                     {cam_id: camera}, one per capture camera folder (0004, 0028, ...)
    Capture/<cam>/images/capture-f<frame>.png,  Capture/<cam>/masks/mask-f<frame>.png
    SMPL/mesh-f<frame>_smpl.pkl             {global_orient [3], body_pose [69], transl [3], betas [10]}

A camera is either the release's OpenCV form {"intrinsics" [3,3], "extrinsics" [3,4] or [4,4] world-to-camera}
or PyTorch3D's `PerspectiveCameras` in NDC {"R" [3,3], "T" [3], "focal_length" [2], "principal_point" [2],
"image_size" [H, W]} (what 4D-Dress loaders build with `cameras_from_opencv_projection`); both end in OpenCV.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from smaga.errors import SmagaError
from smaga.extract.config import ExtractConfig
from smaga.extract.core import (RawSubject, SmplParams, assemble, file_source, image_size, list_images,
                                load_pickle, mask_source, need_keys, select_frames)
from smaga.extract.smpl import smpl_from_arrays
from smaga.io.subject import Camera

DEFAULT_CAMERA = "0004"
FPS = 30.0
FRAME = re.compile(r"capture-f(\d+)\.png$")


def pytorch3d_to_opencv(R: np.ndarray, T: np.ndarray, focal: np.ndarray, pp: np.ndarray,
                        image_size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """PyTorch3D NDC camera (X_view = X_world R + T, +X left, +Y up) -> OpenCV (K [3,3], w2c [4,4]).

    The exact inverse of PyTorch3D's `cameras_from_opencv_projection`: with s = min(H, W) / 2,
    f_px = f_ndc s, c_px = (W / 2, H / 2) - p_ndc s, and x, y of the view frame flipped.
    """
    R, T = np.asarray(R, np.float64), np.asarray(T, np.float64).reshape(3)
    assert R.shape == (3, 3), f"R {R.shape} != (3, 3)"
    H, W = image_size
    s = min(H, W) / 2.0
    f = np.asarray(focal, np.float64).reshape(-1) * s
    fx, fy = (f[0], f[0]) if f.size == 1 else (f[0], f[1])
    c = np.array([W / 2.0, H / 2.0]) - np.asarray(pp, np.float64).reshape(2) * s
    flip = np.array([-1.0, -1.0, 1.0])
    w2c = np.eye(4)
    w2c[:3, :3] = (R * flip[None, :]).T
    w2c[:3, 3] = T * flip
    K = np.array([[fx, 0, c[0]], [0, fy, c[1]], [0, 0, 1.0]])
    return K, w2c


def _camera(entry: dict, where: str, size: tuple[int, int]) -> Camera:
    if "intrinsics" in entry and "extrinsics" in entry:
        K = np.asarray(entry["intrinsics"], np.float64)
        E = np.asarray(entry["extrinsics"], np.float64)
        if K.shape != (3, 3) or E.shape not in ((3, 4), (4, 4)):
            raise SmagaError(f"{where}: intrinsics {K.shape} / extrinsics {E.shape}, need [3,3] / [3,4]")
        w2c = np.eye(4)
        w2c[:3] = E[:3]
    else:
        need_keys(entry, ("R", "T", "focal_length", "principal_point", "image_size"), where)
        hw = tuple(int(v) for v in np.asarray(entry["image_size"]).reshape(-1)[:2])
        if hw != (size[1], size[0]):
            raise SmagaError(f"{where}: image_size {list(hw)} but the images are {size[1]}x{size[0]} (H x W)")
        K, w2c = pytorch3d_to_opencv(np.asarray(entry["R"]).reshape(3, 3), entry["T"], entry["focal_length"],
                                     entry["principal_point"], hw)
    return Camera(K=K, w2c=w2c, width=size[0], height=size[1])


def _smpl(root: Path, frames: list[str]) -> SmplParams:
    rows = []
    for fr in frames:
        path = root / "SMPL" / f"mesh-f{fr}_smpl.pkl"
        if not path.is_file():
            raise SmagaError(f"{path}: missing SMPL parameters for frame {fr} (frame/pose count mismatch)")
        d = load_pickle(path)
        need_keys(d, ("global_orient", "body_pose", "transl", "betas"), str(path))
        rows.append(d)
    stack = {k: np.stack([np.asarray(r[k], np.float64).reshape(-1) for r in rows])
             for k in ("global_orient", "body_pose", "transl")}
    stack["betas"] = np.asarray(rows[0]["betas"], np.float64).reshape(1, -1)
    return smpl_from_arrays(stack, str(root / "SMPL"))


def read(cfg: ExtractConfig) -> RawSubject:
    root = Path(cfg.input)
    if not root.is_dir():
        raise SmagaError(f"{root}: 4D-Dress take folder not found")
    cap = root / "Capture"
    if not (cap / "cameras.pkl").is_file():
        raise SmagaError(f"{cap / 'cameras.pkl'}: missing; {root} is not a 4D-Dress take layout")
    if cfg.split not in ("default", "custom"):
        raise SmagaError(f"extract.split='{cfg.split}': 4D-Dress has no named presets (default = custom: one "
                         f"training camera, start/end/stride, the other cameras every test_view_every frames)")
    cams = load_pickle(cap / "cameras.pkl")
    folders = sorted(p.name for p in cap.iterdir() if p.is_dir() and (p / "images").is_dir())
    if not isinstance(cams, dict) or sorted(cams) != folders:
        have = sorted(cams) if isinstance(cams, dict) else type(cams).__name__
        raise SmagaError(f"{cap / 'cameras.pkl'}: wrong camera count: cameras {have} but camera folders {folders}")
    train = cfg.camera or DEFAULT_CAMERA
    if train not in cams:
        raise SmagaError(f"extract.camera='{train}': not in {cap / 'cameras.pkl'} (has {sorted(cams)})")
    files = list_images(cap / train / "images", "capture image")
    frames = [m.group(1) for m in (FRAME.search(p.name) for p in files) if m]
    if len(frames) != len(files):
        raise SmagaError(f"{cap / train / 'images'}: files not named capture-f<frame>.png")
    picked = select_frames(cfg, len(frames))
    test = [c for c in sorted(cams) if c != train]

    def image(c: str, i: int):
        return file_source(cap / c / "images" / f"capture-f{frames[i]}.png")

    def mask(c: str, i: int):
        return mask_source(cap / c / "masks" / f"mask-f{frames[i]}.png")

    images, masks, index, splits, ids = assemble(train, test, picked, [], cfg.test_view_every, image, mask)
    cameras = {out: _camera(cams[c], f"{cap / 'cameras.pkl'} [{c}]", image_size(Path(images[out][0].label)))
               for out, c in ids.items()}
    meta = {"source": "dress4d", "input": str(root), "cameras": ids, "frames": [frames[i] for i in index]}
    return RawSubject(cameras, images, masks, index, len(frames), splits, FPS,
                      _smpl(root, [frames[i] for i in index]), [], meta)
