"""Writers of tiny fixtures in each dataset layout, rendered from the analytic ball scene of tests/conftest.py."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from smaga.extract.smpl import SMPL_PARENTS
from smaga.io.images import write_image
from smaga.io.subject import Camera
from tests.helpers import look_at_camera, render_ball

RADIUS = 0.25


def ball_centres(T: int) -> np.ndarray:
    """[T, 3] a ball moving on an arc around (0, 0, 1)."""
    ph = np.linspace(0, 1.5, T)
    return np.stack([0.3 * np.sin(ph), 0.1 * np.cos(ph), 1.0 + 0.1 * np.cos(2 * ph)], -1)


def ring_cameras(n: int, size: int, width: int | None = None) -> list[Camera]:
    """n cameras on a ring at 3 m looking at the ball; optionally non-square (width != size)."""
    cams = []
    for k in range(n):
        a = -np.pi / 2 + 2 * np.pi * k / n
        c = look_at_camera(np.array([3 * np.cos(a), 3 * np.sin(a), 1.0 + 0.05 * k]), np.array([0, 0, 1.0]), size)
        if width:
            c.K[0, 2], c.width = width / 2 + 0.3 * k, width
        cams.append(c)
    return cams


def fake_smpl_model(path: Path, seed: int = 0) -> Path:
    """A random model with SMPL's structure (24 joints, SMPL parents) that smplx loads; not the real SMPL."""
    rng = np.random.default_rng(seed)
    V = 40
    J_reg = rng.random((24, V))
    kintree = np.stack([np.where(SMPL_PARENTS < 0, 4294967295, SMPL_PARENTS), np.arange(24)]).astype(np.int64)
    doc = {"v_template": rng.normal(size=(V, 3)) * 0.3 + [0, 0, 1.0], "shapedirs": rng.normal(size=(V, 3, 10)) * 0.01,
           "posedirs": np.zeros((V, 3, 207)), "J_regressor": J_reg / J_reg.sum(1, keepdims=True),
           "kintree_table": kintree, "weights": np.full((V, 24), 1 / 24), "f": np.array([[0, 1, 2]])}
    with open(path, "wb") as f:
        pickle.dump(doc, f)
    return path


def model_rest_joints(path: Path, betas: np.ndarray) -> np.ndarray:
    with open(path, "rb") as f:
        d = pickle.load(f)
    return d["J_regressor"] @ (d["v_template"] + d["shapedirs"][:, :, : len(betas)] @ betas)


def fk(rot: np.ndarray, J: np.ndarray, transl: np.ndarray, Rh: np.ndarray | None = None,
       Th: np.ndarray | None = None) -> np.ndarray:
    """[T, 24, 3] world joint positions of SMPL (optionally then x -> Rh x + Th, the ZJU convention)."""
    out = np.zeros((len(rot), 24, 3))
    for i in range(len(rot)):
        R, p = [None] * 24, np.zeros((24, 3))
        for j in range(24):
            local = Rotation.from_rotvec(rot[i, j]).as_matrix()
            par = SMPL_PARENTS[j]
            R[j] = local if par < 0 else R[par] @ local
            p[j] = J[0] + transl[i] if par < 0 else p[par] + R[par] @ (J[j] - J[par])
        if Rh is not None:
            p = Rotation.from_rotvec(Rh[i]).apply(p) + Th[i]
        out[i] = p
    return out


def render(cam: Camera, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return render_ball(centre, RADIUS, cam)


def write_zju(root: Path, cams: list[Camera], n_frames: int, needed: dict[int, list[int]], seed: int = 0) -> dict:
    """CoreView layout; images only for needed {camera index (0-based): frames}. Returns the ground truth."""
    rng = np.random.default_rng(seed)
    centres = ball_centres(n_frames)
    ims = [{"ims": [f"Camera_B{c + 1}/{i:06d}.png" for c in range(len(cams))]} for i in range(n_frames)]
    annots = {"cams": {"K": [c.K for c in cams], "R": [c.w2c[:3, :3] for c in cams],
                       "T": [c.w2c[:3, 3:4] * 1000.0 for c in cams], "D": [np.zeros((5, 1)) for _ in cams]},
              "ims": ims}
    root.mkdir(parents=True)
    np.save(root / "annots.npy", annots, allow_pickle=True)
    for c, frames in needed.items():
        for i in frames:
            rgb, mask = render(cams[c], centres[i])
            (root / f"Camera_B{c + 1}").mkdir(exist_ok=True)
            write_image(root / ims[i]["ims"][c], rgb)
            kind = "mask" if i % 2 else "mask_cihp"  # HumanNeRF unions both sets; test either alone works
            (root / kind / f"Camera_B{c + 1}").mkdir(parents=True, exist_ok=True)
            write_image(root / kind / f"Camera_B{c + 1}" / f"{i:06d}.png", mask)
    poses = rng.normal(size=(n_frames, 72)) * 0.3
    Rh, Th, betas = rng.normal(size=(n_frames, 3)) * 0.5, rng.normal(size=(n_frames, 3)), rng.normal(size=10)
    (root / "new_params").mkdir()
    for i in range(n_frames):
        np.save(root / "new_params" / f"{i}.npy", {"poses": poses[i:i + 1], "Rh": Rh[i:i + 1], "Th": Th[i:i + 1],
                                                  "shapes": betas[None]}, allow_pickle=True)
    return {"centres": centres, "poses": poses, "Rh": Rh, "Th": Th, "betas": betas}
