"""`smaga preset-tables`: the main subject and every preset side by side, with the bars each figure is held to.

Reads, for `subject` and every key of `presets.subjects` (all under `paths.root`):
  data/prepared/<s>/meta.json             the benchmark's framing and motion (smaga synth's "benchmark")
  data/canonical/<s>/pgi_metrics.json     PGI coverage, precision, silhouette IoU (smaga distill)
  reports/stages/nerf4d/<s>/summary.json         the 4D NeRF's stage time
  reports/stages/<smad.method>/<s>/summary.json  the deformer's training time and peak memory
  reports/metrics/<s>/<method>.json       every split's image and 3D metrics of `evaluate.methods`
Writes <root>/reports/presets/
  benchmark.csv  one line per synthetic subject: the training frames' mask height, scored frames, clips, bars
  pgi.csv        one line per subject: the PGI figures and whether each meets its bar
  methods.csv    one line per (subject, split): every method of `evaluate.methods` side by side, the first one's
                 PSNR gain over each other one, its bar judged against the second
  index.html     the three tables (self-contained)
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import jinja2
import pandas as pd

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.atomic import atomic_dir
from smaga.io.outputs import SUMMARY

# The acceptance bars of PGI and SMAD (docs/pgi.md, docs/smad.md): a column says whether a figure meets its bar.
PGI_AT_LEAST = {"coverage": 0.95, "precision": 0.90, "silhouette_iou": 0.90}
PGI_AT_MOST = {"nerf4d_seconds": 480.0}
PSNR_GAIN_BAR = 1.3  # dB of the first method over the second on `BAR_SPLIT`
BAR_SPLIT = "test_pose"
TRAIN_SECONDS_BAR, TRAIN_RSS_MB_BAR = 1200.0, 6144.0
# The benchmark as a capture (docs/prepared_subject.md): the subject fills the training frames, hundreds of
# moving training frames from several clips, enough scored new motion
BENCHMARK_AT_LEAST = {"train_mask_height_min": 0.65, "train_scored_frames": 600, "train_clips": 5,
                      "test_pose_scored_frames": 150}
# metrics JSON keys: the methods table's columns, one per method (LPIPS only where the real network ran)
METRICS = ["psnr", "psnr_person", "psnr_garment", "ssim", "lpips", "lpips_proxy", "garment_error_mm",
           "garment_tracking_mm", "body_error_mm", "body_tracking_mm", "motion_error"]


def _json(path: Path) -> dict:
    if not path.is_file():
        raise SmagaError(f"{path}: missing (run the subject's stages first: `make run`, then `make presets`)")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise SmagaError(f"{path}: invalid JSON ({err})") from None


def subjects(cfg: SmagaConfig) -> dict[str, str]:
    """subject name -> its garment kind, the main subject first."""
    out = {cfg.subject.name: cfg.subject.garment.kind}
    for name, preset in cfg.presets.subjects.items():
        if name in out:
            raise SmagaError(f"presets.subjects: '{name}' is also the main subject (subject.name); drop one of them")
        out[name] = preset.garment.kind
    return out


def pgi_row(cfg: SmagaConfig, name: str) -> dict:
    """One subject's PGI figures (distill's metrics, the NeRF's stage time) and whether each meets its bar."""
    pgi = _json(cfg.paths.canonical(name) / "pgi_metrics.json")
    nerf = _json(cfg.paths.stage_report("nerf4d", name) / SUMMARY)
    row = {"subject": name, "coverage": pgi.get("coverage_gaussians", math.nan),
           "coverage_template": pgi.get("coverage_template", math.nan),
           "precision": pgi.get("precision_gaussians", math.nan),
           "silhouette_iou": pgi.get("silhouette_iou", math.nan), "n_gaussians": pgi.get("n_gaussians"),
           "nerf4d_seconds": nerf.get("seconds", {}).get("total", math.nan)}
    row |= {f"{key}_met": bool(row[key] >= bar) for key, bar in PGI_AT_LEAST.items()}
    row |= {f"{key}_met": bool(row[key] <= bar) for key, bar in PGI_AT_MOST.items()}
    return row


def benchmark_row(cfg: SmagaConfig, name: str) -> dict | None:
    """One synthetic subject's benchmark figures (meta.json's "benchmark") and whether each meets its bar; None
    for a subject without them (an extracted video)."""
    meta = _json(cfg.paths.prepared(name) / "meta.json")
    bench = meta.get("benchmark")
    if bench is None:
        return None
    row = {"subject": name, "train_mask_height_min": bench["train_mask_height_min"],
           "train_mask_height_mean": bench["train_mask_height_mean"],
           "train_scored_frames": bench["scored_frames"]["train"], "train_clips": len(bench["clips"]["train"]),
           "test_pose_scored_frames": bench["scored_frames"]["test_pose"],
           "ood_scored_frames": bench["scored_frames"]["ood"]}
    return row | {f"{key}_met": bool(row[key] >= bar) for key, bar in BENCHMARK_AT_LEAST.items()}


def method_rows(cfg: SmagaConfig, name: str, kind: str) -> list[dict]:
    """One line per split of a subject: every method's metrics side by side, the first method's PSNR gain over
    the second (`psnr_gain`, the bar's) and over each further one (`psnr_gain_over_<method>`: the C0 control
    says what the deformer adds), the bars (kind: garment)."""
    methods = list(cfg.evaluate.methods)
    if len(methods) < 2:
        raise SmagaError(f"evaluate.methods: {methods}: the tables compare the first method with the second")
    ours, base = methods[:2]
    folder = cfg.paths.reports() / "metrics" / name
    docs = {m: _json(folder / f"{m}.json") for m in methods}
    summary = _json(cfg.paths.stage_report(cfg.smad.method, name) / SUMMARY)
    rows = []
    for split in [s for s in docs[ours] if s != "protocol"]:
        row = {"subject": name, "control": kind == "tight", "split": split}
        for key in METRICS:
            values = [docs[m].get(split, {}).get(key) for m in methods]
            if all(v is None for v in values):
                continue
            row |= {f"{key}_{m}": math.nan if v is None else float(v) for m, v in zip(methods, values)}
        gain = {m: row.get(f"psnr_{ours}", math.nan) - row.get(f"psnr_{m}", math.nan) for m in methods[1:]}
        row["psnr_gain"] = gain[base]
        row |= {f"psnr_gain_over_{m}": gain[m] for m in methods[2:]}
        if split == BAR_SPLIT:
            lower = [row.get(f"{k}_{ours}", math.nan) < row.get(f"{k}_{base}", math.nan)
                     for k in ("lpips_proxy", "garment_error_mm")]  # NaN (not measured) is never lower
            row["bar_met"] = bool(row["psnr_gain"] >= PSNR_GAIN_BAR and all(lower))
        row["train_seconds"] = summary.get("train_seconds", math.nan)
        row["peak_rss_mb"] = summary.get("peak_rss_mb", math.nan)
        row["budget_met"] = bool(row["train_seconds"] <= TRAIN_SECONDS_BAR and row["peak_rss_mb"] <= TRAIN_RSS_MB_BAR)
        rows.append(row)
    return rows


def build_tables(cfg: SmagaConfig) -> dict[str, pd.DataFrame]:
    """The PGI table (a line per subject) and the methods table (a line per subject and split)."""
    names = subjects(cfg)
    methods = [line for name, kind in names.items() for line in method_rows(cfg, name, kind)]
    bench = [row for row in (benchmark_row(cfg, n) for n in names) if row is not None]
    return {"benchmark": pd.DataFrame(bench), "pgi": pd.DataFrame([pgi_row(cfg, n) for n in names]),
            "methods": pd.DataFrame(methods)}


def _cell(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if math.isnan(value) else (f"{value:.4f}" if abs(value) < 1 else f"{value:.2f}")
    return str(value)


def render_page(cfg: SmagaConfig, tables: dict[str, pd.DataFrame]) -> str:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"), autoescape=True,
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    sections = [{"name": name, "columns": list(t.columns),
                 "rows": [[_cell(v) for v in rec] for rec in t.astype(object).itertuples(index=False)]}
                for name, t in tables.items()]
    methods = list(cfg.evaluate.methods)
    return env.get_template("presets.html.j2").render(
        sections=sections, ours=methods[0], base=methods[1], others=methods[2:],
        bars=PGI_AT_LEAST | PGI_AT_MOST | BENCHMARK_AT_LEAST, gain=PSNR_GAIN_BAR, split=BAR_SPLIT,
        train_seconds=TRAIN_SECONDS_BAR, train_mb=TRAIN_RSS_MB_BAR, profile=cfg.profile.name)


def run(cfg: SmagaConfig) -> None:
    tables = build_tables(cfg)
    with atomic_dir(cfg.paths.reports() / "presets") as tmp:
        for name, table in tables.items():
            table.to_csv(tmp / f"{name}.csv", index=False, float_format="%.6g")
        (tmp / "index.html").write_text(render_page(cfg, tables))
    for row in tables["pgi"].itertuples(index=False):
        print(f"preset-tables: {row.subject}: coverage {row.coverage:.3f}, precision {row.precision:.3f}, "
              f"IoU {row.silhouette_iou:.3f}, nerf4d {row.nerf4d_seconds:.0f} s")
