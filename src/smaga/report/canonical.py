"""The canonical Gaussians in the report: PGI's scores (pgi_metrics.json) and a turntable of gaussians.ply.

Both come from `smaga distill`'s `paths.canonical(subject)`; a workspace without it (no trained stage) shows
them as absent. The turntable is rendered on the CPU with `smaga.render` from TURNTABLE_VIEWS cameras evenly
spaced around the vertical (z) axis through the Gaussians' bounding box, so its bytes depend only on the .ply,
the render config and the thread count.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.ply import GaussianPly, read_ply
from smaga.render import RenderConfig
from smaga.report import media, plots

# (pgi_metrics.json key, label); all are fractions in [0, 1], and only a subject with gt/ has them
PGI_SCORES = [
    ("coverage_gaussians", "garment coverage, PGI"),
    ("coverage_template", "garment coverage, template"),
    ("precision_gaussians", "surface precision, PGI"),
    ("precision_template", "surface precision, template"),
    ("silhouette_iou", "4D NeRF silhouette IoU"),
]
TURNTABLE_VIEWS = 24
TURNTABLE_SIZE = 128  # pixels, square
TURNTABLE_FPS = 12.0
FOV_DEG = 40.0
ELEVATION_DEG = 15.0  # the cameras look slightly down on the subject
OPAQUE = 0.05  # Gaussians below this opacity do not count towards the framed bounding box


def pgi_section(folder: Path) -> dict:
    """`{uri, absent, why}`: the bar figure of the PGI_SCORES present, the labels (or the file) that are absent
    and why (a subject without gt/ has no scores; NaN: the NeRF's metrics were missing)."""
    path = folder / "pgi_metrics.json"
    if not path.is_file():
        return {"uri": None, "absent": [path.name], "why": "run `smaga distill`"}
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise SmagaError(f"{path}: invalid JSON ({err})") from None
    if not isinstance(doc, dict):
        raise SmagaError(f"{path}: expected a JSON object, got {type(doc).__name__}")
    bars, absent = {}, []
    for key, label in PGI_SCORES:
        value = doc.get(key)
        finite = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if finite:
            bars[label] = float(value)
        else:
            absent.append(label)
    why = "the subject has no ground truth" if doc.get("ground_truth") is False else "missing or NaN"
    return {"uri": plots.pgi_plot(bars) if bars else None, "absent": absent, "why": why}


def orbit_cameras(centre: np.ndarray, radius: float, views: int, size: int) -> tuple[np.ndarray, np.ndarray]:
    """World-to-camera matrices [views, 4, 4] (OpenCV axes) and the shared intrinsics [3, 3] of cameras that
    circle the vertical axis through `centre`, the first in front (-y), each framing the section through
    `centre` of the sphere of `radius` (the bounding box's half diagonal) with a 5 % margin."""
    half = math.radians(FOV_DEG) / 2
    distance = 1.05 * radius / math.tan(half)
    elev = math.radians(ELEVATION_DEG)
    viewmats = np.zeros((views, 4, 4))
    for k in range(views):
        angle = 2.0 * math.pi * k / views
        eye = centre + distance * np.array([math.sin(angle) * math.cos(elev), -math.cos(angle) * math.cos(elev),
                                            math.sin(elev)])  # fmt: skip
        fwd = (centre - eye) / np.linalg.norm(centre - eye)
        right = np.cross(fwd, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        R = np.stack([right, np.cross(fwd, right), fwd])  # rows: x right, y down, z forward
        viewmats[k, :3, :3], viewmats[k, :3, 3], viewmats[k, 3, 3] = R, -R @ eye, 1.0
    f = 0.5 * size / math.tan(half)
    return viewmats, np.array([[f, 0.0, size / 2], [0.0, f, size / 2], [0.0, 0.0, 1.0]])


def framing(g: GaussianPly) -> tuple[np.ndarray, float]:
    """Centre and radius of the bounding box of the opaque Gaussians (all of them when none is)."""
    opaque = g.means[g.opacity_logits > math.log(OPAQUE / (1.0 - OPAQUE))]  # sigmoid(logit) > OPAQUE
    pts = (opaque if len(opaque) else g.means).astype(np.float64)
    lo, hi = pts.min(0), pts.max(0)
    return 0.5 * (lo + hi), max(0.5 * float(np.linalg.norm(hi - lo)), 1e-3)


def turntable_frames(path: Path, render_cfg: RenderConfig) -> list[np.ndarray]:
    """The TURNTABLE_VIEWS renders [S, S, 3] uint8 of the .ply at `path`, over white (fails naming the file)."""
    import torch

    from smaga.render import render

    g = read_ply(path)
    if not len(g.means):
        raise SmagaError(f"{path}: no Gaussians")
    if not all(np.isfinite(a).all() for a in (g.means, g.sh_dc, g.sh_rest, g.log_scales, g.quats)):
        raise SmagaError(f"{path}: non-finite Gaussian parameters")
    sh = np.concatenate([g.sh_dc[:, None], g.sh_rest], axis=1)
    degree = math.isqrt(sh.shape[1]) - 1
    if (degree + 1) ** 2 != sh.shape[1] or degree > 3:
        raise SmagaError(f"{path}: {sh.shape[1] - 1} f_rest coefficients per channel, expected 0, 3, 8 or 15")
    viewmats, K = orbit_cameras(*framing(g), TURNTABLE_VIEWS, TURNTABLE_SIZE)
    cfg = dataclasses.replace(render_cfg, backend="auto") if render_cfg.backend == "gsplat" else render_cfg
    def t(a: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(np.ascontiguousarray(a), dtype=torch.float32)

    with torch.no_grad():
        out = render(t(g.means), t(g.quats), t(np.exp(g.log_scales)), torch.sigmoid(t(g.opacity_logits)), t(sh),
                     t(viewmats), t(np.repeat(K[None], TURNTABLE_VIEWS, 0)), TURNTABLE_SIZE, TURNTABLE_SIZE,
                     torch.ones(3), sh_degree=degree, config=cfg)  # fmt: skip
    images = out.image.clamp(0.0, 1.0).numpy()
    return [media.to_uint8(img) for img in images]


def turntable_section(folder: Path, render_cfg: RenderConfig) -> dict:
    """`{uri, absent}`: the turntable as an animated GIF URI, or None and why."""
    path = folder / "gaussians.ply"
    if not path.is_file():
        return {"uri": None, "absent": f"no {path.name}", "views": TURNTABLE_VIEWS}
    frames = turntable_frames(path, render_cfg)
    return {"uri": media.gif_uri(frames, TURNTABLE_FPS), "absent": None, "views": TURNTABLE_VIEWS}


def canonical_section(cfg: SmagaConfig, subject: str) -> dict:
    """What the page shows of a subject's canonical Gaussians."""
    folder = cfg.paths.canonical(subject)
    return {"folder": str(folder.relative_to(cfg.paths.base)), "pgi": pgi_section(folder),
            "turntable": turntable_section(folder, cfg.render)}
