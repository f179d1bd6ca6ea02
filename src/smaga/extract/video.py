"""A video file (mp4, mov, avi, ... decoded by the ffmpeg that imageio-ffmpeg bundles)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smaga.errors import SmagaError
from smaga.extract.config import ExtractConfig
from smaga.extract.core import FrameSource, RawSubject, select_frames
from smaga.extract.monocular import monocular_subject, plate_indices


def decode(path: Path, keep: set[int] | None = None) -> tuple[dict[int, np.ndarray], int, float, tuple[int, int]]:
    """Decode a video, keeping the frames in `keep` (all if None) as uint8 [H, W, 3].

    The whole file is decoded even when fewer frames are kept, because user pose / mask files must match
    the input's true frame count, which container headers do not state reliably.

    Returns (frames by index, frame count, fps, (width, height)).
    """
    import imageio_ffmpeg

    if not path.is_file():
        raise SmagaError(f"{path}: video file not found")
    try:
        gen = imageio_ffmpeg.read_frames(str(path), pix_fmt="rgb24")
        meta = gen.__next__()
        w, h = meta["size"]
        frames, n = {}, 0
        for raw in gen:
            if keep is None or n in keep:
                frames[n] = np.frombuffer(raw, np.uint8).reshape(h, w, 3).copy()
            n += 1
    except (OSError, RuntimeError, KeyError, StopIteration) as err:
        raise SmagaError(f"{path}: cannot decode video ({str(err).splitlines()[0] if str(err) else err!r})") from None
    if n == 0:
        raise SmagaError(f"{path}: video has no frames")
    return frames, n, float(meta.get("fps") or 30.0), (w, h)


def read_mask_video(path: Path, n_input: int) -> dict[int, np.ndarray]:
    """A mask video (grey or RGB, person bright) -> {frame: [H, W] float32 in {0, 1}}; count must match."""
    frames, n, _, _ = decode(path)
    if n != n_input:
        raise SmagaError(f"{path}: mask video has {n} frames, the input has {n_input}")
    # lossy codecs smear a binary mask: threshold at mid-grey
    return {i: (f.mean(-1) > 127.5).astype(np.float32) for i, f in frames.items()}


def read(cfg: ExtractConfig) -> RawSubject:
    path = Path(cfg.input)
    _, n, _, _ = decode(path, keep=set())
    keep = set(select_frames(cfg, n)) | set(plate_indices(cfg, n))
    frames, _, fps, size = decode(path, keep)

    def image(i: int) -> FrameSource:
        return FrameSource(f"{path} frame {i}", lambda: frames[i].astype(np.float32) / 255.0)

    meta = {"source": "video", "input": str(path), "frames": n, "fps": fps}
    return monocular_subject(cfg, n, size, fps, image, meta)
