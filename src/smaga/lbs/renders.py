"""Drive the trained avatar with a split's poses and write what `evaluate` reads (docs/conventions.md).

    <renders>/<split>/<cam>/<t:05d>.png   8-bit sRGB over black
    <renders>/<split>/centres.npy         [F, N, 3] float32 posed centres, frames in splits.json order
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from smaga.errors import SmagaError
from smaga.io.images import write_image
from smaga.io.subject import PreparedSubject
from smaga.lbs.data import camera, driving
from smaga.lbs.model import LbsAvatar
from smaga.render import RenderConfig, render


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """PSNR in dB of two [H, W, 3] images in [0, 1] (after the 8-bit rounding the PNG applies)."""
    mse = float(np.mean((np.round(a * 255) / 255 - b) ** 2))
    return float("inf") if mse == 0 else -10.0 * np.log10(mse)


@torch.no_grad()
def render_split(model: LbsAvatar, subject: PreparedSubject, split_name: str, canonical: int, dest: Path,
                 rcfg: RenderConfig, device: torch.device) -> dict[str, float]:  # fmt: skip
    """Render every (camera, frame) of a split into `dest` (a folder inside an atomic write).

    Returns: {"psnr": mean PSNR against the split's frames, "frames": F, "images": number written}.
    """
    splits = subject.splits()
    if split_name not in splits:
        raise SmagaError(f"{subject.root / 'splits.json'}: split '{split_name}' (lbs.render_splits) not found")
    split = splits[split_name]
    drive = driving(subject, split.frames, canonical)
    cams = {c: camera(subject, c, split.frames) for c in split.cameras}
    centres = np.zeros((len(split.frames), model.n_gaussians, 3), np.float32)
    scores = []
    bar = tqdm(split.frames, desc=f"render lbs: {split_name}", unit="frame", mininterval=5.0)
    for k, t in enumerate(bar):
        posed = model(drive.bones[k].to(device), drive.local_rot[k].to(device))
        centres[k] = posed.means.cpu().numpy()
        for cam_id, cam in cams.items():
            out = render(posed.means, None, None, posed.opacities, posed.colors, cam.viewmat.to(device),
                         cam.K[k].to(device), cam.width, cam.height, config=rcfg, covars=posed.covariances)  # fmt: skip
            img = out.image.clamp(0, 1).cpu().numpy()
            folder = dest / cam_id
            folder.mkdir(parents=True, exist_ok=True)
            write_image(folder / f"{t:05d}.png", img)
            scores.append(psnr(img, subject.frame(cam_id, t)))
    np.save(dest / "centres.npy", centres)
    return {"psnr": float(np.mean(scores)) if scores else float("nan"), "frames": len(split.frames),
            "images": len(scores)}  # fmt: skip
