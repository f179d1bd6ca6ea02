"""The prepared-subject layout: the one contract every stage after `synth` / `extract` reads.

    <root>/data/prepared/<subject>/
      frames/<cam>/<t:05d>.png   8-bit sRGB RGB, black background
      masks/<cam>/<t:05d>.png    8-bit, 255 = person
      cameras.json               {"fps", "convention": "opencv", "cameras": {cam: {K, w2c, width, height,
                                 "K_frames" (optional): [T, 3, 3] intrinsics per global frame}}}
      poses.npz                  joint_names [J], parents [J], rest_joints [J,3], rotations [T,J,3]
                                 (local axis-angle, joint 0 = global orientation), transl [T,3]
      splits.json                {split: {"cameras": [...], "sequences": [{"name", "frames": [...]}]}}
      gt/ (synthetic only)       body_vertices [T,Vb,3], body_faces [Fb,3], garment_vertices [T,Vg,3],
                                 garment_faces [Fg,3], skinning_weights [Vb,J]  (.npy, metres, world frame)
      meta.json                  generator, seed, settings

`t` indexes one global timeline; each sequence starts in its own rest pose. See docs/prepared_subject.md.
"""

from __future__ import annotations

import json
import sys
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from smaga.errors import SmagaError
from smaga.io.images import read_image, write_image

SPLITS = ("train", "test_pose", "test_view", "ood")
GT_ARRAYS = ("body_vertices", "body_faces", "garment_vertices", "garment_faces", "skinning_weights")


@dataclass
class Camera:
    K: np.ndarray  # [3, 3] pixel intrinsics, OpenCV convention (x right, y down, z forward; pixel centre +0.5)
    w2c: np.ndarray  # [4, 4] world-to-camera
    width: int
    height: int
    # [T, 3, 3] intrinsics per global frame, or None: a camera that follows the subject by cropping to it (a
    # zoom and a principal-point shift per frame, as monocular pipelines crop every frame to the person)
    K_frames: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.K_frames is not None:
            assert self.K_frames.ndim == 3 and self.K_frames.shape[1:] == (3, 3), \
                f"K_frames {self.K_frames.shape} != [T, 3, 3]"

    def at(self, t: int) -> Camera:
        """The camera as it was at global frame `t` (itself when its intrinsics do not change)."""
        if self.K_frames is None:
            return self
        if not 0 <= t < len(self.K_frames):
            raise SmagaError(f"camera: frame {t} outside the {len(self.K_frames)} frames of its K_frames")
        return Camera(K=self.K_frames[t], w2c=self.w2c, width=self.width, height=self.height)

    def Ks(self, frames: list[int]) -> np.ndarray:
        """[F, 3, 3] intrinsics at the global frames `frames`."""
        return np.stack([self.at(t).K for t in frames]) if frames else np.zeros((0, 3, 3))

    def to_json(self) -> dict[str, Any]:
        doc = {"K": self.K.tolist(), "w2c": self.w2c.tolist(), "width": self.width, "height": self.height}
        if self.K_frames is not None:
            doc["K_frames"] = np.round(self.K_frames, 6).tolist()
        return doc


@dataclass
class Sequence:
    name: str
    frames: list[int]  # global frame indices, consecutive in time
    # frames rendered and rolled out through but left out of every metric (a synthetic clip's settle and blend
    # frames: the rest pose, which every method gets right and which would dilute the motion)
    unscored: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        stray = sorted(set(self.unscored) - set(self.frames))
        assert not stray, f"sequence {self.name}: unscored frames {stray[:5]} are not among its frames"

    @property
    def scored(self) -> list[int]:
        skip = set(self.unscored)
        return [t for t in self.frames if t not in skip]


@dataclass
class Split:
    cameras: list[str]
    sequences: list[Sequence]

    @property
    def frames(self) -> list[int]:
        return [t for s in self.sequences for t in s.frames]

    @property
    def scored(self) -> list[int]:
        return [t for s in self.sequences for t in s.scored]


@dataclass
class Poses:
    joint_names: list[str]  # [J]
    parents: np.ndarray  # [J] int, -1 for the root
    rest_joints: np.ndarray  # [J, 3] joint positions of the rest pose (world, metres)
    rotations: np.ndarray  # [T, J, 3] local axis-angle, joint 0 = global orientation
    transl: np.ndarray  # [T, 3] root translation

    def __post_init__(self) -> None:
        J = len(self.joint_names)
        T = self.rotations.shape[0]
        assert self.parents.shape == (J,), f"parents {self.parents.shape} != ({J},)"
        assert self.rest_joints.shape == (J, 3), f"rest_joints {self.rest_joints.shape} != ({J}, 3)"
        assert self.rotations.shape == (T, J, 3), f"rotations {self.rotations.shape} != ({T}, {J}, 3)"
        assert self.transl.shape == (T, 3), f"transl {self.transl.shape} != ({T}, 3)"


def _frame_name(t: int) -> str:
    return f"{t:05d}.png"


def present_splits(subject: PreparedSubject, wanted: list[str], key: str) -> tuple[list[str], list[str]]:
    """The splits of `wanted` (config key `key`) that the subject has, and those it has not, said on stderr: a
    capture has no held-out views and no ood clip, and its stages render and score what it has."""
    have = subject.splits()
    absent = [s for s in wanted if s not in have]
    if absent:
        print(f"{subject.root / 'splits.json'}: no split {absent} ({key}); going on with the others",
              file=sys.stderr)
    return [s for s in wanted if s in have], absent


class SubjectWriter:
    """Writes a prepared subject into a folder (use inside `atomic_dir`); `close()` checks completeness."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self._written: set[tuple[str, int]] = set()

    def frame(self, cam: str, t: int, rgb: np.ndarray, mask: np.ndarray) -> None:
        """rgb [H, W, 3] in [0, 1] sRGB; mask [H, W] or [H, W, 1] in [0, 1]."""
        assert rgb.ndim == 3 and rgb.shape[-1] == 3, f"rgb {rgb.shape} != [H, W, 3]"
        assert mask.shape[:2] == rgb.shape[:2], f"mask {mask.shape} vs rgb {rgb.shape}"
        for kind, img in (("frames", rgb), ("masks", mask)):
            folder = self.root / kind / cam
            folder.mkdir(parents=True, exist_ok=True)
            write_image(folder / _frame_name(t), img)
        self._written.add((cam, t))

    def cameras(self, cams: dict[str, Camera], fps: float) -> None:
        doc = {"fps": float(fps), "convention": "opencv", "cameras": {k: c.to_json() for k, c in cams.items()}}
        (self.root / "cameras.json").write_text(json.dumps(doc, indent=1))

    def poses(self, poses: Poses) -> None:
        np.savez(
            self.root / "poses.npz",
            joint_names=np.asarray(poses.joint_names),
            parents=np.asarray(poses.parents, np.int64),
            rest_joints=np.asarray(poses.rest_joints, np.float32),
            rotations=np.asarray(poses.rotations, np.float32),
            transl=np.asarray(poses.transl, np.float32),
        )

    def splits(self, splits: dict[str, Split]) -> None:
        doc = {
            name: {"cameras": s.cameras,
                   "sequences": [{"name": q.name, "frames": q.frames, "unscored": q.unscored} for q in s.sequences]}
            for name, s in splits.items()
        }
        (self.root / "splits.json").write_text(json.dumps(doc, indent=1))

    def gt(self, **arrays: np.ndarray) -> None:
        unknown = set(arrays) - set(GT_ARRAYS)
        assert not unknown, f"unknown gt arrays {sorted(unknown)}; expected {GT_ARRAYS}"
        (self.root / "gt").mkdir(exist_ok=True)
        for name, arr in arrays.items():
            np.save(self.root / "gt" / f"{name}.npy", arr)

    def meta(self, meta: dict[str, Any]) -> None:
        (self.root / "meta.json").write_text(json.dumps(meta, indent=1, default=str))

    def close(self) -> None:
        """Fail if a split names a (camera, frame) that was not written."""
        subject = PreparedSubject(self.root)
        for name, split in subject.splits().items():
            for cam in split.cameras:
                missing = [t for t in split.frames if (cam, t) not in self._written]
                if missing:
                    raise SmagaError(f"{self.root}: split {name} camera {cam}: frames {missing[:5]} not written")


class PreparedSubject:
    """Read access to a prepared subject, validating each file on first use."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        if not self.root.is_dir():
            raise SmagaError(f"{self.root}: prepared subject not found (run `smaga synth` or `smaga extract`)")

    def _json(self, name: str) -> Any:
        path = self.root / name
        if not path.is_file():
            raise SmagaError(f"{path}: missing")
        try:
            return json.loads(path.read_text())
        except json.JSONDecodeError as err:
            raise SmagaError(f"{path}: invalid JSON ({err})") from None

    @property
    def name(self) -> str:
        return self.root.name

    def fps(self) -> float:
        return float(self._json("cameras.json")["fps"])

    def cameras(self) -> dict[str, Camera]:
        doc = self._json("cameras.json")
        out = {}
        for cam, c in doc.get("cameras", {}).items():
            try:
                K, w2c = np.asarray(c["K"], np.float64), np.asarray(c["w2c"], np.float64)
                Kt = np.asarray(c["K_frames"], np.float64) if "K_frames" in c else None
                size = int(c["width"]), int(c["height"])
            except (KeyError, TypeError, ValueError) as err:
                raise SmagaError(f"{self.root / 'cameras.json'}: camera {cam}: bad entry ({err})") from None
            bad_kt = Kt is not None and (Kt.ndim != 3 or Kt.shape[1:] != (3, 3))
            if K.shape != (3, 3) or w2c.shape != (4, 4) or bad_kt:
                raise SmagaError(f"{self.root / 'cameras.json'}: camera {cam}: K {K.shape}, w2c {w2c.shape}"
                                 + (f", K_frames {Kt.shape} (expected [T, 3, 3])" if Kt is not None else ""))
            if not (np.isfinite(K).all() and np.isfinite(w2c).all() and (Kt is None or np.isfinite(Kt).all())):
                raise SmagaError(f"{self.root / 'cameras.json'}: camera {cam}: K or w2c has NaN or inf")
            if size[0] < 1 or size[1] < 1:
                raise SmagaError(f"{self.root / 'cameras.json'}: camera {cam}: size {size[0]}x{size[1]}")
            out[cam] = Camera(K=K, w2c=w2c, width=size[0], height=size[1], K_frames=Kt)
        if not out:
            raise SmagaError(f"{self.root / 'cameras.json'}: no cameras")
        return out

    def poses(self) -> Poses:
        path = self.root / "poses.npz"
        if not path.is_file():
            raise SmagaError(f"{path}: missing")
        try:
            with np.load(path, allow_pickle=False) as z:
                poses = Poses(
                    joint_names=[str(n) for n in z["joint_names"]],
                    parents=z["parents"],
                    rest_joints=z["rest_joints"],
                    rotations=z["rotations"],
                    transl=z["transl"],
                )
        except (KeyError, AssertionError, ValueError, OSError, zipfile.BadZipFile) as err:
            raise SmagaError(f"{path}: not a pose file ({type(err).__name__}: {err})") from None
        if not all(np.isfinite(a).all() for a in (poses.rest_joints, poses.rotations, poses.transl)):
            raise SmagaError(f"{path}: rest_joints, rotations or transl has NaN or inf")
        return poses

    def splits(self) -> dict[str, Split]:
        doc = self._json("splits.json")
        out = {}
        for name, s in doc.items():
            try:
                # "unscored" is optional: a subject without it scores every frame (extracted videos)
                seqs = [Sequence(q["name"], [int(t) for t in q["frames"]], [int(t) for t in q.get("unscored", [])])
                        for q in s["sequences"]]
                out[name] = Split(cameras=list(s["cameras"]), sequences=seqs)
            except (KeyError, TypeError, ValueError, AssertionError) as err:
                raise SmagaError(f"{self.root / 'splits.json'}: split '{name}': {err!r}") from None
        return out

    def frame(self, cam: str, t: int) -> np.ndarray:
        """[H, W, 3] float32 sRGB in [0, 1]."""
        path = self.root / "frames" / cam / _frame_name(t)
        if not path.is_file():
            raise SmagaError(f"{path}: missing frame")
        return read_image(path, channels=3)

    def mask(self, cam: str, t: int) -> np.ndarray:
        """[H, W] float32 in [0, 1]."""
        path = self.root / "masks" / cam / _frame_name(t)
        if not path.is_file():
            raise SmagaError(f"{path}: missing mask")
        return read_image(path, channels=1)[..., 0]

    def has_gt(self) -> bool:
        return (self.root / "gt").is_dir()

    def gt(self, name: str, mmap: bool = True) -> np.ndarray:
        assert name in GT_ARRAYS, f"unknown gt array {name}; expected one of {GT_ARRAYS}"
        path = self.root / "gt" / f"{name}.npy"
        if not path.is_file():
            raise SmagaError(f"{path}: missing ground truth")
        return np.load(path, mmap_mode="r" if mmap else None)

    def meta(self) -> dict[str, Any]:
        return self._json("meta.json")
