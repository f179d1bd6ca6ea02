"""What every reader shares: frame sources, frame selection, split assembly and image decoding.

A reader turns one input layout into a `RawSubject`: OpenCV cameras at native resolution, lazy frame (and
mask) sources on the prepared subject's global timeline `t`, the dataset's SMPL parameters if any, and the
splits. Everything after that (masking, poses, crop, writing) is the same for every source (stage.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from smaga.errors import SmagaError
from smaga.extract.config import ExtractConfig
from smaga.io.images import read_image
from smaga.io.subject import Camera, Sequence, Split

IMAGE_EXTS = (".png", ".jpg", ".jpeg", ".exr", ".tif", ".tiff")
LINEAR_EXTS = (".exr", ".hdr")


@dataclass
class FrameSource:
    """One lazily loaded image; `label` names the file (and frame) in error messages."""

    label: str
    load: Callable[[], np.ndarray]


@dataclass
class SmplParams:
    """Per-frame SMPL parameters in the dataset's convention; rows follow the timeline t."""

    global_orient: np.ndarray  # [T, 3] axis-angle
    body_pose: np.ndarray  # [T, 23, 3] axis-angle
    transl: np.ndarray  # [T, 3] metres
    betas: np.ndarray  # [B] shape coefficients (one shape per subject)
    Rh: np.ndarray | None = None  # [T, 3] EasyMocap/ZJU extra rotation about the origin, applied after SMPL
    Th: np.ndarray | None = None  # [T, 3] EasyMocap/ZJU extra translation, applied after Rh
    source: str = ""  # the file(s) these came from, for error messages

    def __post_init__(self) -> None:
        T = self.global_orient.shape[0]
        assert self.global_orient.shape == (T, 3), f"global_orient {self.global_orient.shape} != ({T}, 3)"
        assert self.body_pose.shape == (T, 23, 3), f"body_pose {self.body_pose.shape} != ({T}, 23, 3)"
        assert self.transl.shape == (T, 3), f"transl {self.transl.shape} != ({T}, 3)"
        for name in ("Rh", "Th"):
            v = getattr(self, name)
            assert v is None or v.shape == (T, 3), f"{name} {None if v is None else v.shape} != ({T}, 3)"


@dataclass
class RawSubject:
    cameras: dict[str, Camera]  # output id (cam00 = training camera) -> camera at native resolution
    images: dict[str, dict[int, FrameSource]]  # cam -> t -> sRGB [H, W, 3] in [0, 1]
    masks: dict[str, dict[int, FrameSource]] | None  # the layout's masks (same keys), [H, W] in [0, 1]
    input_index: list[int]  # [T] the input frame number of each t (rows of user pose / mask files)
    n_input: int  # how many frames the input has (what user pose / mask files must match)
    splits: dict[str, Split]
    fps: float
    smpl: SmplParams | None = None
    plate_frames: list[FrameSource] = field(default_factory=list)  # clean-plate background frames (cam00)
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def T(self) -> int:
        return len(self.input_index)


def select_frames(cfg: ExtractConfig, n: int) -> list[int]:
    """Indices into n input frames kept by start / end / stride / max_frames."""
    if cfg.stride < 1 or cfg.start < 0 or cfg.max_frames < 0:
        raise SmagaError(f"extract: stride {cfg.stride} must be >= 1, start {cfg.start} and max_frames "
                         f"{cfg.max_frames} >= 0")
    end = n if cfg.end < 0 else min(cfg.end, n)
    picked = list(range(cfg.start, end, cfg.stride))
    if cfg.max_frames:
        picked = picked[: cfg.max_frames]
    if not picked:
        raise SmagaError(f"{cfg.input}: no frames selected (input has {n}; start {cfg.start}, end {cfg.end}, "
                         f"stride {cfg.stride})")
    return picked


def require_default_selection(cfg: ExtractConfig, preset: str, owner: str = "",
                              hint: str = "; use extract.split=custom to choose frames yourself") -> None:
    """What fixes the frames (a split preset, or `owner`: a takes file) rejects the selection keys instead of
    silently ignoring them."""
    default = ExtractConfig(source=cfg.source, input=cfg.input)
    for key in ("start", "end", "stride", "max_frames", "holdout"):
        if getattr(cfg, key) != getattr(default, key):
            raise SmagaError(f"extract.{key}={getattr(cfg, key)} conflicts with {owner or f'split preset {preset!r}'}"
                             f", which fixes its frames{hint}")


def list_images(folder: Path, what: str = "image") -> list[Path]:
    """Sorted image files of a folder (error if the folder is missing or holds none)."""
    if not folder.is_dir():
        raise SmagaError(f"{folder}: {what} folder not found")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_EXTS and not p.name.startswith("."))
    if not files:
        raise SmagaError(f"{folder}: no {what} files ({', '.join(IMAGE_EXTS)})")
    return files


def image_size(path: Path) -> tuple[int, int]:
    """(width, height) from the file header."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise SmagaError(f"{path}: cannot read image ({oiio.geterror() or 'unknown format'})")
    spec = inp.spec()
    inp.close()
    return spec.width, spec.height


def to_srgb(linear: np.ndarray) -> np.ndarray:
    """Linear light [..., 3] -> sRGB in [0, 1]; values above 1 are clipped (no tone mapping)."""
    import colour

    return np.asarray(colour.cctf_encoding(np.clip(linear, 0.0, 1.0), function="sRGB"), np.float32)


def read_rgb(path: Path, linear: bool = False) -> np.ndarray:
    """An image file as sRGB [H, W, 3] float32; EXR (and `linear` input) converted from linear light."""
    if not path.is_file():
        raise SmagaError(f"{path}: frame file missing")
    img = read_image(path, channels=3)
    return to_srgb(img) if linear or path.suffix.lower() in LINEAR_EXTS else img


def read_mask(path: Path) -> np.ndarray:
    """A mask file (image or .npy) as [H, W] float32 in [0, 1]; any non-zero value of an 8-bit file = person."""
    if not path.is_file():
        raise SmagaError(f"{path}: mask file missing")
    if path.suffix == ".npy":
        m = np.load(path)
        if m.ndim == 3:
            m = m[..., 0]
        return (m > 0).astype(np.float32) if m.dtype != np.float32 else np.clip(m, 0, 1)
    m = read_image(path, channels=1)[..., 0]
    # dataset masks are 0/1 or 0/255 label images: treat any label as person
    return (m > 0.5 / 255).astype(np.float32)


def file_source(path: Path, linear: bool = False) -> FrameSource:
    return FrameSource(str(path), lambda: read_rgb(path, linear))


def mask_source(*paths: Path) -> FrameSource:
    """The union of the masks in `paths` that exist (ZJU ships two mask sets); error if none does."""

    def load() -> np.ndarray:
        found = [p for p in paths if p.is_file()]
        if not found:
            raise SmagaError(f"{paths[0]}: mask file missing")
        return np.maximum.reduce([read_mask(p) for p in found])

    return FrameSource(str(paths[0]), load)


def assemble(
    train_cam: Any,
    test_cams: list[Any],
    train_frames: list[int],
    test_pose_frames: list[int],
    test_view_every: int,
    image: Callable[[Any, int], FrameSource],
    mask: Callable[[Any, int], FrameSource] | None,
) -> tuple[dict[str, dict[int, FrameSource]], dict[str, dict[int, FrameSource]] | None, list[int], dict[str, Split],
           dict[str, Any]]:
    """Lay input frames on the global timeline and build the splits every reader uses.

    train_frames / test_pose_frames are input frame numbers; t runs over them in that order. The training
    camera becomes cam00; test_cams become cam01... and see every `test_view_every`-th training frame.

    Returns (images, masks, input_index, splits, camera ids {output id: input id}).
    """
    input_index = list(train_frames) + list(test_pose_frames)
    t_train = list(range(len(train_frames)))
    t_pose = list(range(len(train_frames), len(input_index)))
    ids = {"cam00": train_cam, **{f"cam{k + 1:02d}": c for k, c in enumerate(test_cams)}}
    splits = {"train": Split(["cam00"], [Sequence("train", t_train)])}
    if t_pose:
        splits["test_pose"] = Split(["cam00"], [Sequence("test_pose", t_pose)])
    t_view = t_train[:: max(test_view_every, 1)]
    if test_cams:
        splits["test_view"] = Split(list(ids)[1:], [Sequence("train", t_view)])
    images: dict[str, dict[int, FrameSource]] = {}
    masks: dict[str, dict[int, FrameSource]] | None = {} if mask else None
    for out, cam in ids.items():
        ts = t_train + t_pose if out == "cam00" else t_view
        images[out] = {t: image(cam, input_index[t]) for t in ts}
        if masks is not None and mask is not None:
            masks[out] = {t: mask(cam, input_index[t]) for t in ts}
    return images, masks, input_index, splits, ids


def holdout_split(frames: list[int], holdout: float) -> tuple[list[int], list[int]]:
    """Split selected frames into (train, trailing test_pose) by the holdout fraction."""
    if not 0.0 <= holdout < 1.0:
        raise SmagaError(f"extract.holdout={holdout}: must be in [0, 1)")
    n_test = int(round(len(frames) * holdout))
    return frames[: len(frames) - n_test], frames[len(frames) - n_test :]


def load_pickle(path: Path) -> Any:
    import pickle

    if not path.is_file():
        raise SmagaError(f"{path}: missing")
    try:
        with open(path, "rb") as f:
            return pickle.load(f, encoding="latin1")
    except Exception as err:  # any unpickling failure is bad input; name the file
        raise SmagaError(f"{path}: cannot unpickle ({type(err).__name__}: {err})") from None


def load_npz(path: Path, what: str) -> dict[str, np.ndarray]:
    if not path.is_file():
        raise SmagaError(f"{path}: {what} missing")
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError) as err:
        raise SmagaError(f"{path}: unreadable npz ({err})") from None


def need_keys(doc: dict, keys: tuple[str, ...], where: str) -> None:
    missing = [k for k in keys if k not in doc]
    if missing:
        raise SmagaError(f"{where}: missing keys {missing} (has {sorted(doc)})")
