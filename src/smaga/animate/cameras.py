"""Where an animation is seen from: a camera of the subject, fixed or following it, or an orbit around it.

A camera whose cameras.json entry has intrinsics per frame (`K_frames`: the benchmark's cameras, and a capture
cropped to the person) follows the subject on the new motion too: each frame is the fixed view cropped to the
bounding box of a point cloud at that frame (`smaga.synth.cameras.follow_cameras`), the truth's body and garment
when there is one, else the animated Gaussians of every method. `orbit` is the training camera turned about the
vertical axis through the subject, once over the motion, following it.
"""

from __future__ import annotations

import numpy as np

from smaga.errors import SmagaError
from smaga.io.subject import Camera, PreparedSubject

ORBIT = "orbit"


class CameraPath:
    """The camera of every frame of an animation of `n_frames` frames."""

    def __init__(self, subject: PreparedSubject, name: str, n_frames: int, margin: float) -> None:
        cams = subject.cameras()
        base_name = "cam00" if name == ORBIT else name
        if base_name not in cams:
            raise SmagaError(f"animate.camera: '{name}' is not a camera of {subject.root / 'cameras.json'} "
                             f"({', '.join(sorted(cams))}) nor '{ORBIT}'")
        base = cams[base_name]
        self.name, self.n_frames, self.margin = name, n_frames, margin
        self.follows = base.K_frames is not None or name == ORBIT
        self.fixed = Camera(K=base.K.copy(), w2c=base.w2c.copy(), width=base.width, height=base.height)
        self._pivot: np.ndarray | None = None

    @property
    def size(self) -> tuple[int, int]:
        return self.fixed.width, self.fixed.height

    def at(self, k: int, cloud: np.ndarray) -> Camera:
        """Frame k's camera; `cloud` [N, 3] is what a following camera frames (the subject at frame k)."""
        cam = self.fixed
        if self.name == ORBIT:
            if self._pivot is None:  # the subject's centre at the first frame: the orbit's axis
                self._pivot = 0.5 * (cloud.min(0) + cloud.max(0))
            angle = 2.0 * np.pi * k / max(self.n_frames, 1)
            cam = Camera(K=cam.K, w2c=cam.w2c @ np.linalg.inv(_turn(self._pivot, angle)), width=cam.width,
                         height=cam.height)
        if not self.follows:
            return cam
        from smaga.synth import follow_cameras

        return follow_cameras({"c": cam}, [np.asarray(cloud, np.float64)[None]], self.margin)["c"].at(0)


def _turn(pivot: np.ndarray, angle: float) -> np.ndarray:
    """[4, 4] world rotation by `angle` about the vertical (z) axis through `pivot`."""
    c, s = np.cos(angle), np.sin(angle)
    M = np.eye(4)
    M[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    M[:3, 3] = pivot - M[:3, :3] @ pivot
    return M


def frame_cloud(means: list[np.ndarray], opacities: list[np.ndarray], floor: float = 0.05) -> np.ndarray:
    """The points a following camera frames without a truth: every method's Gaussian centres that are not
    transparent (opacity above `floor`; all of them when none is)."""
    pts = [m[o > floor] for m, o in zip(means, opacities)]
    cloud = np.concatenate(pts) if sum(len(p) for p in pts) else np.concatenate(means)
    if not len(cloud) or not np.isfinite(cloud).all():
        raise SmagaError("animate: the animated Gaussians are empty or not finite; nothing to frame")
    return cloud
