"""ZJU-MoCap in the layout HumanNeRF's `tools/prepare_zju_mocap` and ARAH read (one CoreView_<id> folder).

    annots.npy            {"cams": {"K": [C][3,3], "R": [C][3,3], "T": [C][3,1] millimetres, "D": [C][5,1]},
                           "ims": [N] {"ims": [C] image paths relative to the folder}}
    <image path>          e.g. Camera_B1/000000.jpg
    mask/<path>.png, mask_cihp/<path>.png   person masks (HumanNeRF takes their union)
    new_params/<i>.npy (or params/<i>.npy)   {"poses" [1,72], "Rh" [1,3], "Th" [1,3], "shapes" [1,10]}
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smaga.errors import SmagaError
from smaga.extract.config import ExtractConfig
from smaga.extract.core import (RawSubject, assemble, file_source, image_size, mask_source, need_keys,
                                require_default_selection, select_frames, SmplParams)
from smaga.extract.smpl import smpl_from_arrays
from smaga.io.subject import Camera

# Monocular protocols (docs/extract.md#splits): (training camera, test cameras, fixed frames or None), 1-based
PRESETS = {
    "humannerf": (1, list(range(2, 24)), None),  # HumanNeRF / 3DGS-Avatar: camera 1, all frames
    "instant_nvr": (4, None, (0, 500, 5)),  # Instant-NVR / GART / GauHuman: camera 4, 100 frames stride 5
}
FPS = 50.0  # ZJU-MoCap capture rate


def _load_annots(root: Path) -> tuple[dict, list]:
    path = root / "annots.npy"
    if not path.is_file():
        raise SmagaError(f"{path}: missing; {root} is not a ZJU-MoCap (HumanNeRF/ARAH) layout")
    try:
        annots = np.load(path, allow_pickle=True).item()
    except (OSError, ValueError, AttributeError) as err:
        raise SmagaError(f"{path}: unreadable ({err})") from None
    need_keys(annots, ("cams", "ims"), str(path))
    need_keys(annots["cams"], ("K", "R", "T"), f"{path} ['cams']")
    return annots["cams"], list(annots["ims"])


def _camera(cams: dict, c: int, size: tuple[int, int]) -> Camera:
    w2c = np.eye(4)
    w2c[:3, :3] = np.asarray(cams["R"][c], np.float64)
    w2c[:3, 3] = np.asarray(cams["T"][c], np.float64).reshape(3) / 1000.0  # ZJU stores T in millimetres
    return Camera(K=np.asarray(cams["K"][c], np.float64), w2c=w2c, width=size[0], height=size[1])


def _smpl(root: Path, frames: list[int]) -> SmplParams:
    rows = []
    for i in frames:
        path = next((p for p in (root / "new_params" / f"{i}.npy", root / "params" / f"{i}.npy") if p.is_file()),
                    root / "new_params" / f"{i}.npy")
        if not path.is_file():
            raise SmagaError(f"{path}: missing SMPL parameters for frame {i} (frame/pose count mismatch)")
        d = np.load(path, allow_pickle=True).item()
        need_keys(d, ("poses", "Rh", "Th", "shapes"), str(path))
        rows.append(d)
    stack = {k: np.concatenate([np.asarray(r[k]).reshape(1, -1) for r in rows]) for k in ("poses", "Rh", "Th")}
    stack["shapes"] = np.asarray(rows[0]["shapes"]).reshape(1, -1)
    stack["transl"] = np.zeros((len(frames), 3))  # EasyMocap puts the translation in Th
    return smpl_from_arrays(stack, str(root / "new_params"))


def read(cfg: ExtractConfig) -> RawSubject:
    root = Path(cfg.input)
    if not root.is_dir():
        raise SmagaError(f"{root}: ZJU-MoCap folder not found")
    preset = "humannerf" if cfg.split == "default" else cfg.split
    if preset not in PRESETS:
        raise SmagaError(f"extract.split='{cfg.split}': unknown ZJU-MoCap preset; known: {sorted(PRESETS)}")
    if cfg.camera:
        raise SmagaError(f"extract.camera='{cfg.camera}': ZJU-MoCap cameras come from the split preset")
    cams, ims = _load_annots(root)
    n_cams = len(cams["K"])
    if len(cams["R"]) != n_cams or len(cams["T"]) != n_cams or any(len(f["ims"]) != n_cams for f in ims):
        raise SmagaError(f"{root / 'annots.npy'}: wrong camera count: {n_cams} K, {len(cams['R'])} R, "
                         f"{len(cams['T'])} T, frames list {sorted({len(f['ims']) for f in ims})} images")
    train_cam, test_cams, fixed = PRESETS[preset]
    test_cams = [c for c in range(1, n_cams + 1) if c != train_cam] if test_cams is None else test_cams
    if max([train_cam, *test_cams]) > n_cams:
        raise SmagaError(f"{root / 'annots.npy'}: wrong camera count: {n_cams} cameras, split preset "
                         f"'{preset}' needs {max([train_cam, *test_cams])}")
    if fixed:
        require_default_selection(cfg, preset)
        frames = list(range(*fixed))
        if frames[-1] >= len(ims):
            raise SmagaError(f"{root / 'annots.npy'}: {len(ims)} frames, preset '{preset}' needs {frames[-1] + 1}")
    else:
        frames = select_frames(cfg, len(ims))

    def image(c: int, i: int):
        return file_source(root / ims[i]["ims"][c - 1])

    def mask(c: int, i: int):
        rel = Path(ims[i]["ims"][c - 1]).with_suffix(".png")
        return mask_source(root / "mask" / rel, root / "mask_cihp" / rel)

    images, masks, index, splits, ids = assemble(train_cam, test_cams, frames, [], cfg.test_view_every, image, mask)
    cameras = {}
    for out, c in ids.items():
        first = root / ims[frames[0]]["ims"][c - 1]
        if not first.is_file():
            raise SmagaError(f"{first}: frame file missing")
        cameras[out] = _camera(cams, c - 1, image_size(first))
    meta = {"source": "zju_mocap", "input": str(root), "split_preset": preset,
            "cameras": {out: f"camera {c}" for out, c in ids.items()}, "distortion": "ignored (as HumanNeRF)"}
    return RawSubject(cameras, images, masks, index, len(ims), splits, FPS, _smpl(root, index), [], meta)
