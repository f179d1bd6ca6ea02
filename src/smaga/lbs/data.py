"""What the LBS baseline reads from a prepared subject: views (camera + frame), bone transforms, images."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from smaga.body.rotations import axis_angle_to_matrix
from smaga.errors import SmagaError
from smaga.io.subject import PreparedSubject, Split
from smaga.lbs.skinning import bone_transforms


@dataclass
class CameraTensors:
    viewmat: torch.Tensor  # [4, 4] world-to-camera (OpenCV)
    K: torch.Tensor  # [F, 3, 3] intrinsics in pixels at each of the frames the tensors were made for
    width: int
    height: int

    def to(self, device: torch.device) -> CameraTensors:
        return CameraTensors(self.viewmat.to(device), self.K.to(device), self.width, self.height)


@dataclass
class Driving:
    """The skeleton's motion over a list of global frames."""

    frames: list[int]  # [T] global frame indices
    bones: torch.Tensor  # [T, J, 4, 4] canonical -> frame bone transforms
    local_rot: torch.Tensor  # [T, J, 3, 3] local joint rotations (input of the non-rigid offsets)

    def to(self, device: torch.device) -> Driving:
        return Driving(self.frames, self.bones.to(device), self.local_rot.to(device))


def canonical_frame(subject: PreparedSubject, index: int) -> int:
    """Global index of the canonical frame: the `index`-th frame of the train split."""
    frames = subject.splits().get("train")
    if frames is None or not frames.frames:
        raise SmagaError(f"{subject.root / 'splits.json'}: no 'train' split with frames")
    if index >= len(frames.frames):
        raise SmagaError(f"lbs.canonical_frame: {index} >= {len(frames.frames)} train frames of {subject.root}")
    return frames.frames[index]


def driving(subject: PreparedSubject, frames: list[int], canonical: int) -> Driving:
    """Bone transforms and local rotations of `frames` (global indices) from poses.npz."""
    poses = subject.poses()
    T = poses.rotations.shape[0]
    bad = [t for t in [*frames, canonical] if not 0 <= t < T]
    if bad:
        raise SmagaError(f"{subject.root / 'poses.npz'}: frames {bad[:5]} outside 0..{T - 1}")
    rot = axis_angle_to_matrix(torch.as_tensor(poses.rotations[np.asarray(frames, np.int64)], dtype=torch.float32))
    return Driving(list(frames), bone_transforms(poses, frames, canonical), rot)


def camera(subject: PreparedSubject, cam: str, frames: list[int]) -> CameraTensors:
    """The camera's tensors at the global `frames` (K per frame: a camera that crops has its own at each)."""
    cams = subject.cameras()
    if cam not in cams:
        raise SmagaError(f"{subject.root / 'cameras.json'}: camera '{cam}' (named in splits.json) is missing")
    c = cams[cam]
    return CameraTensors(torch.as_tensor(c.w2c, dtype=torch.float32),
                         torch.as_tensor(c.Ks(frames), dtype=torch.float32), c.width, c.height)  # fmt: skip


@dataclass
class TrainViews:
    """Every (camera, frame) image of the train split, held in memory (128^2 x a few hundred frames is MBs)."""

    driving: Driving
    cameras: dict[str, CameraTensors]
    views: list[tuple[str, int]]  # [V] (camera id, position in driving.frames)
    images: list[torch.Tensor]  # [V] of [H, W, 3] sRGB in [0, 1] (cameras may differ in size)

    def to(self, device: torch.device) -> TrainViews:
        return TrainViews(self.driving.to(device), {k: c.to(device) for k, c in self.cameras.items()}, self.views,
                          [img.to(device) for img in self.images])  # fmt: skip


def train_views(subject: PreparedSubject, split: Split, canonical: int) -> TrainViews:
    """Load the train split: its cameras, every frame's image and the frames' bone transforms."""
    frames = split.frames
    drive = driving(subject, frames, canonical)
    cams = {c: camera(subject, c, frames) for c in split.cameras}
    views = [(c, k) for c in split.cameras for k in range(len(frames))]
    images = []
    for c, k in views:
        img = subject.frame(c, frames[k])
        if img.shape[:2] != (cams[c].height, cams[c].width):
            raise SmagaError(f"{subject.root / 'frames' / c / f'{frames[k]:05d}.png'}: {img.shape[1]}x"
                             f"{img.shape[0]}, camera says {cams[c].width}x{cams[c].height}")  # fmt: skip
        images.append(torch.as_tensor(img))
    return TrainViews(drive, cams, views, images)
