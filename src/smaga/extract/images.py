"""An image folder (PNG, JPEG, EXR, TIFF through OpenImageIO); linear / EXR input converted to sRGB."""

from __future__ import annotations

from pathlib import Path

from smaga.extract.config import ExtractConfig
from smaga.extract.core import RawSubject, file_source, image_size, list_images
from smaga.extract.monocular import monocular_subject


def read(cfg: ExtractConfig) -> RawSubject:
    files = list_images(Path(cfg.input), "image")
    size = image_size(files[0])
    meta = {"source": "images", "input": cfg.input, "files": len(files), "linear": cfg.linear}
    return monocular_subject(cfg, len(files), size, cfg.fps or 30.0, lambda i: file_source(files[i], cfg.linear),
                             meta)
