"""`smaga report`: one self-contained `<root>/reports/index.html` comparing the evaluated methods.

Reads `reports/metrics/<subject>/<method>.{json,frames.csv,geometry.csv}` (written by `smaga evaluate`), the
compare split's renders and the prepared subject; the training stages' DVCLive logs (smaga.report.training) and
the canonical Gaussians (smaga.report.canonical) where they exist. Inlines every image, plot and animation as a
`data:` URI; every figure is captioned with the commit and params hash (smaga.report.provenance).
The methods and their order are `evaluate.methods` (the first is the proposed one, the second its baseline).
"""

from __future__ import annotations

import json
from pathlib import Path

import jinja2
import numpy as np
import pandas as pd

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.evaluate import MethodRenders
from smaga.io.atomic import write_text
from smaga.io.subject import SPLITS, PreparedSubject
from smaga.report import canonical, media, paper, plots, provenance, training
from smaga.report.config import ReportConfig
from smaga.report.headline import write_headline

# (metrics JSON key, label, True when higher is better)
METRICS = [
    ("psnr", "PSNR (dB)", True),
    ("psnr_person", "PSNR on the person's pixels (dB)", True),
    ("psnr_garment", "PSNR on the garment's pixels (dB)", True),
    ("ssim", "SSIM", True),
    ("lpips", "LPIPS", False),
    ("lpips_proxy", "LPIPS proxy", False),
    ("motion_error", "motion error (mean)", False),
    ("motion_error_p95", "motion error (p95)", False),
    ("motion_spikes", "motion-error spikes", False),
    ("garment_error_mm", "garment error (mm)", False),
    ("garment_error_mm_p95", "garment error p95 (mm)", False),
    ("body_error_mm", "body error (mm)", False),
    ("garment_tracking_mm", "garment tracking error (mm)", False),
    ("body_tracking_mm", "body tracking error (mm)", False),
    ("centre_error_mm", "centre error (mm)", False),
]


def load_method(folder: Path, method: str) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    """The metrics JSON and the two per-frame tables of one method (fails naming the missing file)."""
    paths = [folder / f"{method}{s}" for s in (".json", ".frames.csv", ".geometry.csv")]
    for path in paths:
        if not path.is_file():
            raise SmagaError(f"{path}: missing (run `smaga evaluate` for method '{method}')")
    try:
        doc = json.loads(paths[0].read_text())
    except json.JSONDecodeError as err:
        raise SmagaError(f"{paths[0]}: invalid JSON ({err})") from None
    return doc, pd.read_csv(paths[1]), pd.read_csv(paths[2])


def _cell(value: float | None) -> str:
    if value is None:
        return "—"
    return f"{value:d}" if isinstance(value, int) else f"{value:.4g}"


def metric_table(docs: dict[str, dict], split: str) -> list[dict]:
    """Rows `{label, better, cells: [{text, best}], paper}` of one split's table (metrics any method has)."""
    rows = []
    for key, label, higher in METRICS:
        values = [docs[m].get(split, {}).get(key) for m in docs]
        present = [v for v in values if v is not None]
        if not present:
            continue
        best = max(present) if higher else min(present)
        cells = [{"text": _cell(v), "best": v is not None and v == best and len(present) > 1} for v in values]
        ref = paper.PSNR_BY_SPLIT.get(split) if key == "psnr" else None
        rows.append({"label": label, "better": "↑" if higher else "↓", "cells": cells,
                     "paper": "—" if ref is None else f"{ref:.2f}"})
    return rows


def spike_summary(docs: dict[str, dict], splits: list[str]) -> list[dict]:
    """Per split: spikes of the first method vs the second and the relative reduction (paper: 35.5 %)."""
    methods = list(docs)
    if len(methods) < 2:
        return []
    out = []
    for split in splits:
        ours, base = (docs[m].get(split, {}).get("motion_spikes") for m in methods[:2])
        if ours is None or base is None:
            continue
        reduction = f"{100 * (base - ours) / base:.1f} %" if base else "—"
        out.append({"split": split, "ours": ours, "base": base, "reduction": reduction})
    return out


def comparison(subject: PreparedSubject, renders: dict[str, MethodRenders], cfg: ReportConfig) -> dict:
    """Side-by-side stills and the animation (gt | methods | error per method) of the compare split."""
    splits = subject.splits()
    # a capture may lack the configured split (ZJU-MoCap's standard protocol has no test_pose): show the first
    # split it has; the heading names the split shown and "Not measured" lists the absent ones
    name = cfg.compare_split if cfg.compare_split in splits else next(s for s in SPLITS if s in splits)
    split = splits[name]
    cam, frames = split.cameras[0], split.frames

    def strip_at(t: int) -> np.ndarray:
        gt = subject.frame(cam, t)
        preds = [r.image(name, cam, t, gt.shape[:2]) for r in renders.values()]
        panels = [gt, *preds, *(media.error_image(p, gt, cfg.error_gain) for p in preds)]
        return media.strip([media.enlarge(media.to_uint8(p), cfg.frame_height) for p in panels])

    still_idx = np.unique(np.linspace(0, len(frames) - 1, max(cfg.stills, 1)).round().astype(int))
    anim_idx = np.unique(np.linspace(0, len(frames) - 1, max(min(cfg.anim_frames, len(frames)), 1)).round().astype(int))
    columns = ["ground truth", *renders, *(f"|{m} − gt| × {cfg.error_gain:g}" for m in renders)]
    return {
        "split": name, "cam": cam, "columns": columns,
        "stills": [{"t": frames[i], "uri": media.png_uri(strip_at(frames[i]))} for i in still_idx],
        "anim": media.gif_uri([strip_at(frames[i]) for i in anim_idx], cfg.anim_fps),
    }


def videos(subject: PreparedSubject, renders: dict[str, MethodRenders], cfg: ReportConfig, fps: float) -> list[dict]:
    """Every frame of each of `cfg.videos`' splits the subject has, ground truth | methods, as inline mp4s."""
    from smaga.io.video import labelled_row

    splits = subject.splits()
    out = []
    for name in [s for s in cfg.videos if s in splits]:
        split = splits[name]
        cam = split.cameras[0]

        def frames(split=split, name=name, cam=cam):
            for t in split.frames:
                gt = subject.frame(cam, t)
                yield labelled_row([gt, *(r.image(name, cam, t, gt.shape[:2]) for r in renders.values())],
                                   ["ground truth", *renders])

        out.append({"split": name, "cam": cam, "frames": len(split.frames),
                    "uri": media.mp4_uri(frames(), fps, cfg.video_crf)})
    return out


def subject_section(cfg: SmagaConfig, name: str) -> dict:
    """Everything the template shows for one subject."""
    folder = cfg.paths.reports() / "metrics" / name
    methods = list(cfg.evaluate.methods)
    loaded = {m: load_method(folder, m) for m in methods}
    docs = {m: loaded[m][0] for m in methods}
    splits = [s for s in docs[methods[0]] if s != "protocol"]
    subject = PreparedSubject(cfg.paths.prepared(name))
    renders = {m: MethodRenders(cfg.paths.renders(m, name), m) for m in methods}
    geometry = {m: loaded[m][2] for m in methods if len(loaded[m][2])}
    proto = docs[methods[0]].get("protocol", {})
    return {
        "name": name,
        "methods": methods,
        "tables": [{"split": s, "rows": metric_table(docs, s)} for s in splits],
        "spikes": spike_summary(docs, splits),
        "motion_plot": plots.motion_plot({m: loaded[m][1] for m in methods}, splits),
        "geometry_plot": plots.geometry_plot(geometry, splits) if geometry else None,
        "comparison": comparison(subject, renders, cfg.report),
        "videos": videos(subject, renders, cfg.report, subject.fps()),
        "training": training.training_section(cfg, name),
        "canonical": canonical.canonical_section(cfg, name),
        "protocol": json.dumps(proto, indent=1),
        "absent": {"geometry": proto.get("geometry") == "no ground truth", "splits": proto.get("splits_absent", [])},
    }


def render_page(sections: list[dict], ablations: bool, origin: str) -> str:
    """The page; `origin` is the provenance line (commit and params hash) of the header and every figure."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
        autoescape=True, undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
    )
    return env.get_template("index.html.j2").render(
        sections=sections, ablations=ablations, paper_main=paper.MAIN_RESULTS,
        spike_reduction=f"{100 * paper.SPIKE_REDUCTION:.1f} %", provenance=origin,
    )


def run(cfg: SmagaConfig) -> None:
    names = list(cfg.report.subjects) or [cfg.subject.name]
    sections = [subject_section(cfg, n) for n in names]
    ablations = (cfg.paths.reports() / "ablations" / "index.html").is_file()
    page = render_page(sections, ablations, provenance.provenance(cfg))
    write_text(cfg.paths.reports() / "index.html", page)
    write_headline(cfg.paths, cfg.subject.name, list(cfg.evaluate.methods))
