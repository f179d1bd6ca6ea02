"""A run's headline figures in one flat JSON, `reports/headline.json`, so that `dvc exp show` lists them in a
row per experiment (`make exps` keeps just these columns):

    headline.<method>.<metric>  test_pose figures of each method of `evaluate.methods` (evaluate's JSON)
    headline.pgi.<figure>       PGI coverage, precision and the 4D NeRF's silhouette IoU (distill's JSON)
    headline.seconds.<stage>    each stage's time, from its summary (reports/stages/<stage>/<subject>/)

A figure a run lacks (no ground truth, a split the subject has none of, a stage that did not run) is left out:
`dvc exp show` prints "-" for it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from smaga.io.atomic import write_text
from smaga.io.outputs import SUMMARY
from smaga.paths import PathsConfig

SPLIT = "test_pose"
METHOD_FIGURES = ("psnr", "psnr_person", "ssim", "lpips_proxy", "lpips", "garment_tracking_mm", "body_tracking_mm")
PGI_FIGURES = {"coverage": "coverage_gaussians", "precision": "precision_gaussians", "silhouette_iou": "silhouette_iou"}
STAGES = ("prepare", "template", "nerf4d", "graph")  # and each method's training stage


def _read(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text()) if path.is_file() else {}


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _seconds(summary: dict[str, Any]) -> float | None:
    """A stage's wall time from its summary: `total_seconds`, `seconds` (a number, or a dict with its
    `total`), or train-lbs's training plus rendering time."""
    value = summary.get("total_seconds", summary.get("seconds"))
    if isinstance(value, dict):
        value = value.get("total")
    if value is None and _finite(summary.get("train_seconds")) and _finite(summary.get("render_seconds")):
        value = summary["train_seconds"] + summary["render_seconds"]
    return round(float(value), 1) if _finite(value) else None


def headline(paths: PathsConfig, subject: str, methods: list[str]) -> dict[str, Any]:
    """The run's headline figures (module docstring), read from the stages' committed metrics."""
    out: dict[str, Any] = {}
    for method in methods:
        split = _read(paths.reports() / "metrics" / subject / f"{method}.json").get(SPLIT, {})
        figures = {k: split[k] for k in METHOD_FIGURES if _finite(split.get(k))}
        if figures:
            out[method] = figures
    pgi = _read(paths.canonical(subject) / "pgi_metrics.json")
    figures = {name: pgi[key] for name, key in PGI_FIGURES.items() if _finite(pgi.get(key))}
    if figures:
        out["pgi"] = figures
    times = {}
    for stage in (*STAGES, *methods):
        t = _seconds(_read(paths.stage_report(stage, subject) / SUMMARY))
        if t is not None:
            times[stage] = t
    if times:
        out["seconds"] = times
    return {"headline": out}


def write_headline(paths: PathsConfig, subject: str, methods: list[str]) -> Path:
    path = paths.reports() / "headline.json"
    write_text(path, json.dumps(headline(paths, subject, methods), indent=1, sort_keys=True) + "\n")
    return path
