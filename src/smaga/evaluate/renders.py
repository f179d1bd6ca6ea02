"""Read access to a method's renders (docs/conventions.md, "Files"), validating as it reads.

    <root>/data/renders/<subject>/<method>/<split>/<cam>/<t:05d>.png   8-bit sRGB, black background
    <root>/data/renders/<subject>/<method>/<split>/centres.npy         [F, N, 3] float32, splits.json order
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smaga.errors import SmagaError
from smaga.io.images import read_image


class MethodRenders:
    """The renders folder of one method; construction fails when the folder is missing."""

    def __init__(self, root: str | Path, method: str) -> None:
        self.root, self.method = Path(root), method
        if not self.root.is_dir():
            raise SmagaError(f"{self.root}: renders of method '{method}' not found (run its render stage first)")

    def image(self, split: str, cam: str, t: int, shape: tuple[int, int]) -> np.ndarray:
        """[H, W, 3] float32 sRGB in [0, 1]; fails unless it exists and is `shape` (H, W)."""
        path = self.root / split / cam / f"{t:05d}.png"
        if not path.is_file():
            raise SmagaError(f"{path}: missing render of method '{self.method}'")
        img = read_image(path, channels=3)
        if img.shape[:2] != tuple(shape):
            raise SmagaError(f"{path}: render is {img.shape[1]}x{img.shape[0]}, ground truth {shape[1]}x{shape[0]}")
        return img

    def centres(self, split: str, n_frames: int) -> np.ndarray:
        """[F, N, 3] float64 deformed centres of a split; fails unless F == `n_frames` and all are finite."""
        path = self.root / split / "centres.npy"
        if not path.is_file():
            raise SmagaError(f"{path}: missing deformed centres of method '{self.method}'")
        try:
            arr = np.load(path)
        except ValueError as err:
            raise SmagaError(f"{path}: unreadable ({err})") from None
        if arr.ndim != 3 or arr.shape[0] != n_frames or arr.shape[2] != 3 or arr.shape[1] == 0:
            raise SmagaError(f"{path}: shape {list(arr.shape)}, expected [{n_frames}, N>0, 3]")
        if not np.isfinite(arr).all():
            raise SmagaError(f"{path}: contains NaN or inf")
        return arr.astype(np.float64)
