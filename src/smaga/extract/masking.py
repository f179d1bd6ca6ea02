"""Person masks: the layout's own, a user mask folder or video, or computed (clean plate, chroma key).

Computed masks are cleaned with scikit-image morphology; file masks are kept as given (they are someone's
annotation, and the tests check they come through unchanged). Every mask feeds a quality summary.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from smaga.errors import SmagaError
from smaga.extract.config import MASK_METHODS, ExtractConfig, MaskConfig
from smaga.extract.core import FrameSource, RawSubject, list_images, read_mask, read_rgb

METHODS = MASK_METHODS


def clean(mask: np.ndarray, cfg: MaskConfig) -> np.ndarray:
    """[H, W] bool -> [H, W] bool: opening (speckle), closing (gaps), small objects and holes removed."""
    from skimage import measure, morphology

    assert mask.ndim == 2, f"mask {mask.shape} != [H, W]"
    m = mask.astype(bool)
    if cfg.open_radius > 0:
        m = morphology.opening(m, morphology.disk(cfg.open_radius))
    if cfg.close_radius > 0:
        m = morphology.closing(m, morphology.disk(cfg.close_radius))
    # component sizes through measure.label: remove_small_objects/holes changed their keywords in 0.26
    if cfg.min_object_area > 0:
        lab = measure.label(m, connectivity=2)
        m = np.bincount(lab.ravel())[lab] >= cfg.min_object_area
        m &= lab > 0
    if cfg.max_hole_area > 0:
        lab = measure.label(~m, connectivity=1)
        border = np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]))
        small = np.bincount(lab.ravel()) < cfg.max_hole_area
        small[border] = False  # background touching the border is not a hole
        small[0] = False
        m |= small[lab]
    return m


def clean_plate(rgb: np.ndarray, plate: np.ndarray, threshold: float) -> np.ndarray:
    """[H, W, 3] frame and empty-scene plate -> [H, W] bool: pixels whose colour moved more than threshold."""
    if rgb.shape != plate.shape:
        raise SmagaError(f"extract.mask.background: the plate is {plate.shape[1]}x{plate.shape[0]}, the frames "
                         f"{rgb.shape[1]}x{rgb.shape[0]}")
    return np.linalg.norm(rgb - plate, axis=-1) > threshold


def chroma(rgb: np.ndarray, key: np.ndarray, threshold: float) -> np.ndarray:
    """[H, W, 3] -> [H, W] bool: pixels farther than threshold from the backdrop colour."""
    return np.linalg.norm(rgb - key.reshape(1, 1, 3), axis=-1) > threshold


def _plate(cfg: ExtractConfig, raw: RawSubject) -> np.ndarray:
    if cfg.mask.background:
        return read_rgb(Path(cfg.mask.background))
    if not raw.plate_frames:
        raise SmagaError("extract.mask.method=clean_plate needs extract.mask.background=IMAGE or "
                         "extract.mask.background_frames=[start, end] (video / images input)")
    # the median ignores a person passing through part of the background range
    return np.median(np.stack([f.load() for f in raw.plate_frames]), axis=0).astype(np.float32)


def mask_fn(cfg: ExtractConfig, raw: RawSubject) -> Callable[[str, int, Callable], tuple[np.ndarray, str]]:
    """(cam, t, rgb loader) -> (mask [H, W] float32 in [0, 1], label naming its file) for the chosen method.

    The frame comes as a loader so that file masks never decode the frame they belong to.
    """
    m = cfg.mask
    if m.method not in METHODS:
        raise SmagaError(f"extract.mask.method='{m.method}': unknown; known: {', '.join(METHODS)}")
    if m.method == "auto":
        if raw.masks is None:
            raise SmagaError(f"{cfg.input}: {cfg.source} input has no masks; set extract.mask.method to files, "
                             f"video, clean_plate or chroma")
        masks = raw.masks
        return lambda cam, t, rgb: (masks[cam][t].load(), masks[cam][t].label)
    if m.method in ("files", "video"):
        if set(raw.cameras) != {"cam00"}:
            raise SmagaError(f"extract.mask.method={m.method}: only for one-camera input (video, images)")
        if not m.path:
            raise SmagaError(f"extract.mask.method={m.method} needs extract.mask.path")
        if m.method == "video":
            from smaga.extract.video import read_mask_video

            frames = read_mask_video(Path(m.path), raw.n_input)
            srcs = {t: FrameSource(f"{m.path} frame {i}", lambda i=i: frames[i]) for t, i in enumerate(raw.input_index)}
        else:
            files = list_images(Path(m.path), "mask")
            if len(files) != raw.n_input:
                raise SmagaError(f"{m.path}: {len(files)} mask files, the input has {raw.n_input} frames")
            srcs = {t: FrameSource(str(files[i]), lambda p=files[i]: read_mask(p)) for t, i in enumerate(raw.input_index)}
        return lambda cam, t, rgb: (srcs[t].load(), srcs[t].label)
    if m.method == "clean_plate":
        plate = _plate(cfg, raw)
        compute = lambda rgb: clean_plate(rgb, plate, m.threshold)  # noqa: E731
    else:
        key = np.asarray(m.key_color, np.float32)
        if key.shape != (3,):
            raise SmagaError(f"extract.mask.key_color={list(m.key_color)}: need 3 values (sRGB 0-1)")
        compute = lambda rgb: chroma(rgb, key, m.key_threshold)  # noqa: E731
    if set(raw.cameras) != {"cam00"} and m.method == "clean_plate":
        raise SmagaError("extract.mask.method=clean_plate: one background plate fits only one-camera input")
    return lambda cam, t, rgb: (clean(compute(rgb()), m).astype(np.float32), raw.images[cam][t].label)


class MaskQuality:
    """Area per frame and frame-to-frame flicker (1 - IoU of consecutive masks) of one camera's masks."""

    def __init__(self) -> None:
        self.area: list[float] = []
        self.flicker: list[float] = []
        self._prev: np.ndarray | None = None

    def add(self, mask: np.ndarray) -> None:
        m = mask > 0.5
        self.area.append(float(m.mean()))
        if self._prev is not None and self._prev.shape == m.shape:
            union = np.logical_or(m, self._prev).sum()
            self.flicker.append(float(1.0 - np.logical_and(m, self._prev).sum() / max(union, 1)))
        self._prev = m

    def summary(self, frames: list[int]) -> dict:
        a, f = np.asarray(self.area), np.asarray(self.flicker or [0.0])
        return {"frames": frames, "area_fraction": [round(v, 6) for v in self.area],
                "flicker": [round(v, 6) for v in self.flicker], "area_mean": float(a.mean()),
                "area_min": float(a.min()), "area_max": float(a.max()), "flicker_mean": float(f.mean()),
                "flicker_max": float(f.max()), "worst_flicker_frame": frames[int(f.argmax()) + 1] if self.flicker else None}
