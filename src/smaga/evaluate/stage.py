"""`smaga evaluate`: score every configured method's renders against the prepared subject.

Writes, per method, under `<root>/reports/metrics/<subject>/`:
  <method>.json           {split: {metric: value}, "protocol": {...}}  (a DVC metrics file)
  <method>.frames.csv     one row per (split, camera, frame): scored, psnr, psnr_person, ssim, lpips_proxy[, lpips],
                          motion_error
  <method>.geometry.csv   one row per (split, frame): scored, coverage and tracking errors in mm (header only
                          without gt/)
  <method>.<split>.csv    for each split name of splits.json's schema: its scored rows in order, numbered by
                          `frame` (what dvc.yaml's `plots:` draw); header only for a split not scored
The JSON summarises the scored frames only (splits.json's `unscored` frames are in the CSVs, flagged).
Every method is scored before anything is written, so a bad render leaves no output at all.
"""

from __future__ import annotations

import dataclasses
import json
from importlib import metadata
from pathlib import Path

import pandas as pd

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.evaluate import real_lpips, scoring
from smaga.evaluate.scoring import score_method
from smaga.evaluate.config import EvaluateConfig
from smaga.evaluate.renders import MethodRenders
from smaga.io.atomic import atomic_file, write_text
from smaga.io.subject import SPLITS, PreparedSubject, Split, present_splits

GEOMETRY_COLUMNS = ["split", "sequence", "t", "scored", *scoring.GEOMETRY_METRICS]
PLOT_COLUMNS = ["frame", "sequence", "cam", "t", "psnr", "psnr_person", "psnr_garment", "ssim", "lpips_proxy",
                "lpips", "motion_error"]
LIBRARIES = ("numpy", "scipy", "scikit-image", "openimageio", "smaga", "lpips")


def metrics_dir(cfg: SmagaConfig) -> Path:
    return cfg.paths.reports() / "metrics" / cfg.subject.name


def _versions() -> dict[str, str]:
    out = {}
    for lib in LIBRARIES:
        try:
            out[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            out[lib] = "not installed"
    return out


def protocol(cfg: EvaluateConfig, subject: PreparedSubject, splits: dict[str, Split],
             lpips_used: bool) -> dict:
    """The settings that make the numbers comparable (recorded next to them in every metrics JSON)."""
    cams = subject.cameras()
    used = sorted({c for s in cfg.splits for c in splits[s].cameras})
    return {
        "subject": subject.name,
        "background": cfg.background,
        "mask_mode": cfg.mask_mode,
        "crop": cfg.crop if cfg.crop == "none" else f"bbox+{cfg.crop_margin}px",
        "resolution": {c: [cams[c].height, cams[c].width] for c in used if c in cams},
        "ssim": {"data_range": 1.0, "channel_axis": -1, "win_size": cfg.ssim.win_size,
                 "gaussian_weights": cfg.ssim.gaussian_weights, "sigma": cfg.ssim.sigma,
                 "use_sample_covariance": cfg.ssim.use_sample_covariance},
        "lpips_proxy": {"scales": cfg.lpips_proxy.scales, "c": cfg.lpips_proxy.c},
        "lpips": f"lpips package, net={cfg.lpips_net}, inputs in [-1, 1]" if lpips_used else "not computed",
        "motion_spike_factor": cfg.motion.spike_factor,
        # the 3D errors need the true surfaces: a capture has none, and says so rather than scoring 0
        "geometry": "gt/" if subject.has_gt() else "no ground truth",
        # the definitions are versioned with the code; the full text would flood `dvc metrics show`
        "definitions": "docs/evaluation.md",
        "splits": list(cfg.splits),
        "libraries": _versions(),
    }


def plot_table(rows: list[dict]) -> pd.DataFrame:
    """A split's scored image rows in order, `frame` counting them: one x axis for every method's plot (every
    method scores the same frames). The columns a row lacks (lpips without the network) are left out."""
    table = pd.DataFrame([r for r in rows if r["scored"]])
    table.insert(0, "frame", range(len(table)))
    return table[[c for c in PLOT_COLUMNS if c in table.columns]] if len(table) else pd.DataFrame(columns=PLOT_COLUMNS)


def _write(folder: Path, method: str, scores: dict[str, scoring.SplitScores], cfg: EvaluateConfig,
           proto: dict) -> None:
    doc = {name: scoring.summarise(s, cfg) for name, s in scores.items()}
    doc["protocol"] = proto
    frames = pd.DataFrame([r for s in scores.values() for r in s.frames])
    geometry = pd.DataFrame([r for s in scores.values() for r in s.geometry], columns=GEOMETRY_COLUMNS)
    tables = [(".frames.csv", frames), (".geometry.csv", geometry)]
    tables += [(f".{name}.csv", plot_table(scores[name].frames if name in scores else [])) for name in SPLITS]
    for suffix, table in tables:
        with atomic_file(folder / f"{method}{suffix}") as tmp:
            table.to_csv(tmp, index=False, float_format="%.9g")
    # the JSON last: it is the file DVC and the report key on
    write_text(folder / f"{method}.json", json.dumps(doc, indent=1) + "\n")


def run(cfg: SmagaConfig) -> None:
    ecfg = cfg.evaluate
    ecfg.check()
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    splits = subject.splits()
    scored, absent = present_splits(subject, list(ecfg.splits), "evaluate.splits")
    ecfg = dataclasses.replace(ecfg, splits=scored)
    # every method's folder is checked before any scoring, so a missing one fails in seconds
    renders = {m: MethodRenders(cfg.paths.renders(m, cfg.subject.name), m) for m in ecfg.methods}
    lpips = real_lpips.load(ecfg.lpips_net) if ecfg.lpips == "auto" else None
    scores = {m: score_method(subject, splits, r, ecfg, lpips) for m, r in renders.items()}
    proto = protocol(ecfg, subject, splits, lpips is not None) | {"splits_absent": absent}
    folder = metrics_dir(cfg)
    folder.mkdir(parents=True, exist_ok=True)
    for method, method_scores in scores.items():
        _write(folder, method, method_scores, ecfg, proto)
