"""Helpers shared across tests/ directories (fixtures stay in tests/conftest.py).

A tiny analytic prepared subject (a moving ball seen by two cameras), subprocess and DVC-log helpers, and
headless chromium. `tests.helpers.imports` holds the static import graph of smaga for the structural tests.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

from smaga.io.atomic import atomic_dir
from smaga.io.subject import Camera, Poses, Sequence, Split, SubjectWriter

REPO = Path(__file__).resolve().parents[2]


def look_at_camera(eye: np.ndarray, target: np.ndarray, size: int, fov_deg: float = 40.0) -> Camera:
    """An OpenCV camera (x right, y down, z forward) at `eye` looking at `target`, world z up."""
    fwd = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(fwd, right)
    R = np.stack([right, down, fwd])
    w2c = np.eye(4)
    w2c[:3, :3], w2c[:3, 3] = R, -R @ eye
    f = 0.5 * size / np.tan(np.radians(fov_deg) / 2)
    K = np.array([[f, 0, size / 2], [0, f, size / 2], [0, 0, 1.0]])
    return Camera(K=K, w2c=w2c, width=size, height=size)


def render_ball(centre: np.ndarray, radius: float, cam: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Exact ray casting of a ball with a latitude-stripe colour: rgb [H,W,3], mask [H,W]."""
    H, W = cam.height, cam.width
    v, u = np.mgrid[0:H, 0:W] + 0.5
    pix = np.stack([u, v, np.ones_like(u)], -1) @ np.linalg.inv(cam.K).T
    R, t = cam.w2c[:3, :3], cam.w2c[:3, 3]
    dirs = pix @ R  # camera rays rotated to world
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    eye = -R.T @ t
    oc = eye - centre
    b = dirs @ oc
    disc = b**2 - (oc @ oc - radius**2)
    hit = disc > 0
    s = -b - np.sqrt(np.maximum(disc, 0))
    p = eye + s[..., None] * dirs - centre
    stripe = (np.floor((p[..., 2] / radius + 1) * 3) % 2)[..., None]
    rgb = np.where(stripe > 0, [0.9, 0.3, 0.2], [0.2, 0.4, 0.9]) * hit[..., None]
    return rgb.astype(np.float32), hit.astype(np.float32)


def zooming(cam: Camera, centres: np.ndarray) -> Camera:
    """`cam` with intrinsics per frame: zoomed by 1 .. 1.5 over the frames and shifted to centre `centres` [T, 3]
    (a camera that crops to a moving subject, `Camera.K_frames`)."""
    T = len(centres)
    pc = centres @ cam.w2c[:3, :3].T + cam.w2c[:3, 3]
    uv = pc[:, :2] / pc[:, 2:] * np.diag(cam.K)[:2] + cam.K[:2, 2]
    Kt = np.repeat(cam.K[None], T, axis=0)
    s = 1.0 + 0.5 * np.arange(T) / max(1, T - 1)
    Kt[:, 0, 0] *= s
    Kt[:, 1, 1] *= s
    Kt[:, :2, 2] = np.array([cam.width, cam.height]) / 2 - s[:, None] * (uv - cam.K[:2, 2])
    return Camera(K=cam.K, w2c=cam.w2c, width=cam.width, height=cam.height, K_frames=Kt)


def make_ball_subject(root: Path, size: int = 24, frames_per_seq: int = 6, follow: bool = False) -> Path:
    """Write a complete prepared subject: a ball moving on a circle, 2 cameras, all four splits; with `follow`,
    the training camera zooms in and keeps the ball centred (intrinsics per frame, `zooming`)."""
    cams = {
        "cam00": look_at_camera(np.array([0.0, -3.0, 1.0]), np.array([0.0, 0.0, 1.0]), size),
        "cam01": look_at_camera(np.array([3.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0]), size),
    }
    names = ["train_a", "train_b", "test_pose", "ood"]
    T = frames_per_seq * len(names)
    phase = np.concatenate([np.linspace(0, 1, frames_per_seq) * (1 + 0.5 * k) for k in range(len(names))])
    centres = np.stack([0.3 * np.sin(phase), np.zeros(T), 1.0 + 0.1 * np.cos(phase)], -1)
    if follow:
        cams["cam00"] = zooming(cams["cam00"], centres)
    seqs = [Sequence(n, list(range(k * frames_per_seq, (k + 1) * frames_per_seq))) for k, n in enumerate(names)]
    splits = {
        "train": Split(["cam00"], seqs[:2]),
        "test_pose": Split(["cam00"], [seqs[2]]),
        "test_view": Split(["cam01"], [Sequence("train_a", seqs[0].frames[::2])]),
        "ood": Split(["cam00"], [seqs[3]]),
    }
    J = 3
    rot = np.zeros((T, J, 3), np.float32)
    rot[:, 1, 0] = phase
    poses = Poses(["Hips", "Spine", "Head"], np.array([-1, 0, 1]), np.array([[0, 0, 1.0], [0, 0, 1.2], [0, 0, 1.5]]),
                  rot, centres.astype(np.float32))
    sphere = np.random.default_rng(0).normal(size=(200, 3))
    sphere = 0.25 * sphere / np.linalg.norm(sphere, axis=1, keepdims=True)
    dest = root / ("ball_follow" if follow else "ball")
    with atomic_dir(dest) as tmp:
        w = SubjectWriter(tmp)
        w.cameras(cams, fps=30.0)
        w.poses(poses)
        w.splits(splits)
        for name, split in splits.items():
            for cam in split.cameras:
                for t in split.frames:
                    rgb, mask = render_ball(centres[t], 0.25, cams[cam].at(t))
                    w.frame(cam, t, rgb, mask)
        verts = (centres[:, None] + sphere[None]).astype(np.float32)
        w.gt(body_vertices=verts[:, :100], garment_vertices=verts[:, 100:],
             body_faces=np.zeros((0, 3), np.int64), garment_faces=np.zeros((0, 3), np.int64),
             skinning_weights=np.ones((100, J), np.float32) / J)
        w.meta({"generator": "tests.helpers.make_ball_subject", "radius": 0.25})
        w.close()
    return dest


def sh_ok(args: list[str], cwd: Path, env: dict[str, str]) -> str:
    """Run a command; fail the test with the tail of its output unless it exits 0; return stdout + stderr."""
    proc = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, f"{' '.join(args)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout + proc.stderr


def stages_ran(dvc_output: str) -> set[str]:
    """The DVC stages a `dvc repro` log says it ran."""
    return set(re.findall(r"Running stage '([^']+)'", dvc_output))


CHROMIUM = shutil.which("chromium")


def chromium(*args: str, profile: Path) -> subprocess.CompletedProcess:
    """Run Debian's chromium headless (installed by `make browser`; a missing browser is a set-up failure)."""
    assert CHROMIUM is not None, "chromium not installed: run `make browser`"
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={profile}"]
    return subprocess.run([CHROMIUM, *flags, *args], capture_output=True, text=True, timeout=120, check=True)
