"""The HTML page of a scored animation: the methods' metrics on the simulated truth, beside the video."""

from __future__ import annotations

from pathlib import Path

import jinja2

# (key of the metrics JSON, label, which way is better)
COLUMNS = (("psnr", "PSNR (dB)", "↑"), ("psnr_person", "person PSNR (dB)", "↑"),
           ("psnr_garment", "garment PSNR (dB)", "↑"), ("ssim", "SSIM", "↑"), ("lpips_proxy", "LPIPS proxy", "↓"),
           ("lpips", "LPIPS", "↓"), ("motion_error", "motion error", "↓"),
           ("garment_tracking_mm", "garment tracking (mm)", "↓"), ("body_tracking_mm", "body tracking (mm)", "↓"),
           ("garment_error_mm", "garment coverage (mm)", "↓"), ("body_error_mm", "body coverage (mm)", "↓"))


def rows(doc: dict, labels: list[str], names: list[str]) -> list[dict]:
    """One row per metric that some method has: its label and each method's value as text, the best marked."""
    out = []
    for key, label, better in COLUMNS:
        values = [doc["methods"][n].get(key) for n in names]
        if all(v is None for v in values):
            continue
        known = [v for v in values if v is not None]
        best = (max if better == "↑" else min)(known) if len(known) > 1 else None
        out.append({"label": f"{label} {better}", "cells": [
            {"text": "–" if v is None else f"{v:.4g}", "best": v is not None and v == best} for v in values]})
    return out


def write_page(path: Path, doc: dict, labels: list[str], names: list[str]) -> None:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"), autoescape=True,
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    path.write_text(env.get_template("index.html.j2").render(doc=doc, labels=labels, rows=rows(doc, labels, names)))
