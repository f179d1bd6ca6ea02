"""Score one method on one split: per-frame image, motion and 3D rows, and their split summary."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from smaga.errors import SmagaError
from smaga.evaluate import geometry, image_metrics, motion
from smaga.evaluate.config import EvaluateConfig
from smaga.evaluate.garment_region import GarmentRegions
from smaga.evaluate.real_lpips import Metric
from smaga.evaluate.renders import MethodRenders
from smaga.io.subject import PreparedSubject, Split

IMAGE_METRICS = ("psnr", "psnr_person", "psnr_garment", "ssim", "lpips_proxy", "lpips")
GEOMETRY_METRICS = ("garment_error_mm", "body_error_mm", "centre_error_mm", "garment_tracking_mm", "body_tracking_mm")


@dataclass
class SplitScores:
    """Per-frame rows of one (method, split): `frames` per (camera, t), `geometry` per t (synthetic only)."""

    frames: list[dict] = field(default_factory=list)
    geometry: list[dict] = field(default_factory=list)


def crop_box(subject: PreparedSubject, split: Split, cam: str, cfg: EvaluateConfig) -> tuple[slice, slice]:
    """The crop of a (split, camera): the whole image, or the bbox of the union of its gt masks + margin."""
    if cfg.crop == "none":
        return slice(None), slice(None)
    union = np.zeros(subject.mask(cam, split.frames[0]).shape, bool)
    for t in split.frames:
        union |= subject.mask(cam, t) > 0.5
    return image_metrics.bbox(union, cfg.crop_margin)


def _image_row(pred: np.ndarray, gt: np.ndarray, person: np.ndarray, mask: np.ndarray | None, cfg: EvaluateConfig,
               lpips: Metric | None) -> dict[str, float]:
    """The image metrics of one frame; `person` is the union of the true and rendered masks, `mask` the pixels
    scored by the others (None: all)."""
    row = {
        "psnr": image_metrics.psnr(pred, gt, mask),
        "psnr_person": image_metrics.psnr(pred, gt, person),
        "ssim": image_metrics.ssim(pred, gt, cfg.ssim, mask),
        "lpips_proxy": image_metrics.lpips_proxy(pred, gt, cfg.lpips_proxy, mask),
    }
    if lpips is not None:
        row["lpips"] = lpips(pred, gt, mask)
    return row


def score_images(subject: PreparedSubject, renders: MethodRenders, name: str, split: Split, cfg: EvaluateConfig,
                 lpips: Metric | None) -> list[dict]:
    """One row per (camera, frame): image metrics and the motion error (NaN on a sequence's first frame)."""
    rows = []
    regions = GarmentRegions.of(subject) if subject.has_gt() else None
    if regions is not None and regions.n_garment_faces == 0:  # no garment mesh: no psnr_garment column
        regions = None
    n_images = len(split.cameras) * sum(len(seq.frames) for seq in split.sequences)
    bar = tqdm(total=n_images, desc=f"evaluate {renders.method}: {name}", unit="image", mininterval=5.0)
    for cam in split.cameras:
        box = crop_box(subject, split, cam, cfg)
        for seq in split.sequences:
            prev, unscored = None, set(seq.unscored)
            for t in seq.frames:
                gt_full = subject.frame(cam, t)
                pred = renders.image(name, cam, t, gt_full.shape[:2])[box]
                gt, gt_mask = gt_full[box], subject.mask(cam, t)[box] > 0.5
                if min(gt.shape[:2]) < cfg.ssim.win_size:
                    raise SmagaError(f"{renders.root / name / cam}: evaluated image {gt.shape[1]}x{gt.shape[0]} "
                                     f"is smaller than evaluate.ssim.win_size={cfg.ssim.win_size}")
                fg = gt_mask | image_metrics.coverage(pred)
                row = {"split": name, "sequence": seq.name, "cam": cam, "t": t, "scored": t not in unscored,
                       **_image_row(pred, gt, fg, fg if cfg.mask_mode == "mask" else None, cfg, lpips)}
                if regions is not None:  # NaN where no garment pixel is visible (the mean skips it)
                    garment = regions.mask(cam, t)[box]
                    row["psnr_garment"] = image_metrics.psnr(pred, gt, garment) if garment.any() else float("nan")
                row["motion_error"] = float("nan")
                if prev is not None:
                    pred_prev, gt_prev, fg_prev = prev
                    row["motion_error"] = motion.motion_error(pred_prev, pred, gt_prev, gt, fg | fg_prev)
                prev = (pred, gt, fg)
                rows.append(row)
                bar.update(1)
    bar.close()
    return rows


def score_geometry(subject: PreparedSubject, renders: MethodRenders, name: str, split: Split,
                   cfg: EvaluateConfig) -> list[dict]:
    """One row per frame of the split: coverage errors and tracking errors of the deformed centres (mm).

    The tracking ties are made once, at the split's first frame (every sequence starts at the settled rest pose).
    """
    centres = renders.centres(name, len(split.frames))
    garment, body = subject.gt("garment_vertices"), subject.gt("body_vertices")
    beyond = [t for t in split.frames if t >= len(garment) or t >= len(body)]
    if beyond:
        raise SmagaError(f"{subject.root / 'gt'}: frame {beyond[0]} beyond the ground truth ({len(garment)} frames)")
    t0 = split.frames[0]
    truth0 = {"garment": np.asarray(garment[t0]), "body": np.asarray(body[t0])}
    ties = {part: geometry.tie(v, centres[0], cfg.tracking_k) for part, v in truth0.items()}
    rows, i = [], 0
    bar = tqdm(total=len(split.frames), desc=f"evaluate {renders.method}: {name} geometry", unit="frame",
               mininterval=5.0)
    for seq in split.sequences:
        unscored = set(seq.unscored)
        for t in seq.frames:
            truth = {"garment": np.asarray(garment[t]), "body": np.asarray(body[t])}
            row = {"split": name, "sequence": seq.name, "t": t, "scored": t not in unscored,
                   **geometry.frame_errors(centres[i], truth["garment"], truth["body"])}
            for part in truth:
                row[f"{part}_tracking_mm"] = geometry.MM * geometry.tracking_error(
                    ties[part], truth0[part], centres[0], truth[part], centres[i])
            rows.append(row)
            i += 1
            bar.update(1)
    bar.close()
    return rows


def summarise(scores: SplitScores, cfg: EvaluateConfig) -> dict[str, float]:
    """The `{metric: value}` of a split over its scored frames: image means, motion summary, 3D means (and
    garment p95)."""
    frames = [r for r in scores.frames if r["scored"]]
    geometry_rows = [r for r in scores.geometry if r["scored"]]
    out: dict[str, float] = {"n_images": len(frames)}
    for key in IMAGE_METRICS:
        values = [r[key] for r in frames if key in r and not np.isnan(r[key])]
        if values:
            out[key] = float(np.mean(values))
    errors = np.array([r["motion_error"] for r in frames if not np.isnan(r["motion_error"])])
    out.update(motion.summarise(errors, cfg.motion.spike_factor) if errors.size else {"motion_frames": 0})
    if geometry_rows:
        for key in GEOMETRY_METRICS:
            out[key] = float(np.mean([r[key] for r in geometry_rows]))
        out["garment_error_mm_p95"] = float(np.percentile([r["garment_error_mm"] for r in geometry_rows], 95))
    return out


def score_method(subject: PreparedSubject, splits: dict[str, Split], renders: MethodRenders, cfg: EvaluateConfig,
                 lpips: Metric | None) -> dict[str, SplitScores]:
    """Per-frame rows of every configured split of one method."""
    out = {}
    for name in cfg.splits:
        scores = SplitScores(frames=score_images(subject, renders, name, splits[name], cfg, lpips))
        if subject.has_gt():
            scores.geometry = score_geometry(subject, renders, name, splits[name], cfg)
        out[name] = scores
    return out
