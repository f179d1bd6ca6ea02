"""A run's headline figures in one flat JSON, `reports/headline.json`, so that `dvc exp show` lists them in a
row per experiment (`make exps` keeps just these columns):

    headline.<method>.<metric>  test_pose figures of each method of `evaluate.methods` (evaluate's JSON)
    headline.pgi.<figure>       PGI coverage, precision and the 4D NeRF's silhouette IoU (distill's JSON)

A figure a run lacks (no ground truth, a split the subject has none of) is left out: `dvc exp show` prints "-".
No stage times: they change when a stage reruns to the same outputs, and the report would go stale with them;
`make exps` shows them from each stage's own summary (reports/stages/<stage>/<subject>/summary.json).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from smaga.io.atomic import write_text
from smaga.paths import PathsConfig

SPLIT = "test_pose"
METHOD_FIGURES = ("psnr", "psnr_person", "ssim", "lpips_proxy", "lpips", "garment_tracking_mm", "body_tracking_mm")
PGI_FIGURES = {"coverage": "coverage_gaussians", "precision": "precision_gaussians", "silhouette_iou": "silhouette_iou"}


def _read(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text()) if path.is_file() else {}


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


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
    return {"headline": out}


def write_headline(paths: PathsConfig, subject: str, methods: list[str]) -> Path:
    path = paths.reports() / "headline.json"
    write_text(path, json.dumps(headline(paths, subject, methods), indent=1, sort_keys=True) + "\n")
    return path
