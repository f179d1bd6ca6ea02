"""`smaga extract`: one reader per source kind -> masks, poses, crop -> a prepared subject, written atomically."""

from __future__ import annotations

import dataclasses
import importlib
import json
from pathlib import Path
from typing import Callable

import numpy as np

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.extract.config import SOURCES, ExtractConfig
from smaga.extract.core import RawSubject
from smaga.extract.crop import Box, crop_camera, crop_image, subject_box
from smaga.extract.masking import MaskQuality, mask_fn
from smaga.extract.smpl import read_pose_file, smpl_shape, smpl_to_poses
from smaga.io.atomic import atomic_dir
from smaga.io.subject import Camera, Poses, SubjectWriter

READERS = {
    "video": "smaga.extract.video",
    "images": "smaga.extract.images",
    "zju_mocap": "smaga.extract.zju_mocap",
    "people_snapshot": "smaga.extract.people_snapshot",
    "dress4d": "smaga.extract.dress4d",
}
assert tuple(READERS) == SOURCES, "ExtractConfig.check names the readers' source kinds"


def read_source(cfg: ExtractConfig) -> RawSubject:
    if cfg.source not in READERS:
        raise SmagaError(f"extract.source='{cfg.source}': unknown layout; known: {', '.join(READERS)}")
    if not cfg.input:
        raise SmagaError(f"extract.input is empty: give the {cfg.source} input path (extract.input=PATH)")
    return importlib.import_module(READERS[cfg.source]).read(cfg)


# the layouts whose files are pickles (np.load(allow_pickle=True) or pickle.load), and what they are
PICKLED = {"zju_mocap": "annots.npy and new_params/*.npy", "dress4d": "Capture/cameras.pkl and SMPL/*.pkl"}


def refuse_pickles(cfg: ExtractConfig) -> None:
    """Stop before reading when the input holds pickles and extract.allow_pickle is false (they can run code)."""
    if cfg.allow_pickle:
        return
    what = PICKLED.get(cfg.source)
    if what is None and cfg.poses.smpl_model.endswith(".pkl"):
        what = f"the SMPL model {cfg.poses.smpl_model}"
    if what is not None:
        raise SmagaError(f"{cfg.input or cfg.poses.smpl_model}: reading {what} unpickles them, which can run code; "
                         f"set extract.allow_pickle=true if you trust these files (or give an .npz SMPL model)")


def poses_of(cfg: ExtractConfig, raw: RawSubject) -> Poses:
    if cfg.poses.file:
        poses = read_pose_file(Path(cfg.poses.file), raw.input_index, raw.n_input, cfg.poses.smpl_model)
    elif raw.smpl is not None:
        poses = smpl_to_poses(raw.smpl, cfg.poses.smpl_model)
    else:
        raise SmagaError(f"{cfg.input}: {cfg.source} input carries no poses; supply extract.poses.file=POSES.npz "
                         f"(schema: docs/extract.md#poses)")
    assert poses.rotations.shape[0] == raw.T, f"poses {poses.rotations.shape[0]} rows != {raw.T} frames"
    return poses


def _checked(img: np.ndarray, cam: Camera, label: str, what: str) -> np.ndarray:
    if img.shape[:2] != (cam.height, cam.width):
        raise SmagaError(f"{label}: {what} is {img.shape[1]}x{img.shape[0]}, the camera's images are "
                         f"{cam.width}x{cam.height}")
    return img


def _survey(cfg: ExtractConfig, raw: RawSubject, cam: str, masks: Callable) -> tuple[Box, MaskQuality]:
    """Pass 1 over one camera: check every mask, measure it, and find the crop around their union."""
    c, quality, box = raw.cameras[cam], MaskQuality(), None
    for t in sorted(raw.images[cam]):
        src = raw.images[cam][t]
        m, label = masks(cam, t, lambda: _checked(src.load(), c, src.label, "frame"))
        m = _checked(m, c, label, "mask")
        quality.add(m)
        if quality.area[-1] < cfg.mask.min_area_fraction:
            raise SmagaError(f"{label}: empty mask (person covers {quality.area[-1]:.3%} of the image; "
                             f"extract.mask.min_area_fraction={cfg.mask.min_area_fraction})")
        ys, xs = np.nonzero(m > 0.5)
        b = (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)
        box = b if box is None else (min(box[0], b[0]), min(box[1], b[1]), max(box[2], b[2]), max(box[3], b[3]))
    return subject_box(box, c.width, c.height, cfg), quality


def run(cfg: SmagaConfig) -> None:
    ex = cfg.extract
    if cfg.subject.kind != "extracted":
        raise SmagaError(f"subject.kind='{cfg.subject.kind}' (subject {cfg.subject.name}): extract writes only "
                         f"'extracted' subjects; use subject=custom subject.name=NAME")
    refuse_pickles(ex)
    raw = read_source(ex)
    poses = poses_of(ex, raw)
    masks = mask_fn(ex, raw)
    dest = cfg.paths.prepared(cfg.subject.name)
    with atomic_dir(dest) as tmp:
        writer, cams, quality, boxes = SubjectWriter(tmp), {}, {}, {}
        for cam in raw.images:
            box, q = _survey(ex, raw, cam, masks)
            cams[cam], boxes[cam] = crop_camera(raw.cameras[cam], box), dataclasses.asdict(box)
            quality[cam] = q.summary(sorted(raw.images[cam]))
            for t in sorted(raw.images[cam]):
                src = raw.images[cam][t]
                rgb = _checked(src.load(), raw.cameras[cam], src.label, "frame")
                m = masks(cam, t, lambda rgb=rgb: rgb)[0]
                # the layout's frames have a black background: composite over black before resampling
                writer.frame(cam, t, crop_image(rgb * m[..., None], box), np.clip(crop_image(m, box), 0, 1))
        writer.cameras(cams, raw.fps)
        writer.poses(poses)
        writer.splits(raw.splits)
        (tmp / "mask_quality.json").write_text(json.dumps(quality, indent=1))
        writer.meta({"generator": "smaga.extract", **raw.meta, "crop": boxes, "mask_method": ex.mask.method,
                     "smpl": smpl_shape(ex.poses.file, ex.poses.smpl_model, raw.smpl),
                     "settings": dataclasses.asdict(ex)})
        writer.close()
