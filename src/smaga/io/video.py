"""H.264 video written frame by frame (imageio-ffmpeg), and labelled rows of images for side-by-side videos."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from smaga.errors import SmagaError

LABEL_HEIGHT = 14  # pixels of the caption strip above each tile


def to_uint8(rgb: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.clip(np.round(np.asarray(rgb) * 255.0), 0, 255).astype(np.uint8))


class VideoWriter:
    """An mp4 at `path`, streamed: frames go to ffmpeg as they come, so memory is flat in the frame count.

    Written under a temporary name and renamed by `close()`; `abort()` (or an exception inside `with`) removes it.
    """

    def __init__(self, path: str | Path, fps: float, crf: int = 18) -> None:
        self.path, self.fps, self.crf = Path(path), float(fps), int(crf)
        self.tmp = self.path.with_name(f".{self.path.stem}.tmp-{os.getpid()}{self.path.suffix}")
        self._writer = None
        self.size: tuple[int, int] | None = None
        self.frames = 0

    def write(self, rgb: np.ndarray) -> None:
        """One frame, [H, W, 3] float in [0, 1] or uint8; every frame the size of the first."""
        import imageio_ffmpeg

        img = rgb if rgb.dtype == np.uint8 else to_uint8(rgb)
        h, w = img.shape[:2]
        if self._writer is None:
            self.size = (w, h)
            self._writer = imageio_ffmpeg.write_frames(
                str(self.tmp), (w, h), fps=self.fps, codec="libx264", pix_fmt_out="yuv420p", macro_block_size=1,
                output_params=["-crf", str(self.crf)], ffmpeg_log_level="error")
            self._writer.send(None)  # start the encoder
        elif (w, h) != self.size:
            raise SmagaError(f"{self.path}: frame {self.frames} is {w}x{h}, the video {self.size[0]}x{self.size[1]}")
        self._writer.send(np.ascontiguousarray(img))
        self.frames += 1

    def close(self) -> None:
        if self._writer is None:
            raise SmagaError(f"{self.path}: no frame written")
        self._writer.close()
        self._writer = None
        os.replace(self.tmp, self.path)

    def abort(self) -> None:
        if self._writer is not None:
            try:
                self._writer.close()
            except Exception:  # noqa: BLE001 - the encoder may already be gone; the file is removed anyway
                pass
            self._writer = None
        self.tmp.unlink(missing_ok=True)

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, kind, *_) -> None:
        self.abort() if kind is not None else self.close()


def read_video(path: str | Path) -> tuple[int, tuple[int, int]]:
    """(frame count, (width, height)) of a video, decoding every frame (a check that the file is whole)."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    return sum(1 for _ in reader), tuple(meta["size"])


def labelled_row(images: list[np.ndarray], labels: list[str]) -> np.ndarray:
    """Images [H, W, 3] (float in [0, 1]) side by side, each under a caption strip; [H + LABEL_HEIGHT, sum W, 3]."""
    from PIL import Image, ImageDraw

    assert len(images) == len(labels) and images, (len(images), len(labels))
    h = images[0].shape[0]
    assert all(im.shape[0] == h for im in images), [im.shape for im in images]
    tiles = []
    for img, label in zip(images, labels):
        strip = Image.new("RGB", (img.shape[1], LABEL_HEIGHT), (0, 0, 0))
        ImageDraw.Draw(strip).text((3, 1), label, fill=(255, 255, 255))
        tiles.append(np.concatenate([np.asarray(strip), to_uint8(img)], axis=0))
    return np.concatenate(tiles, axis=1)
