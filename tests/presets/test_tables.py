"""`smaga preset-tables` on hand-written metric files: the figures land in the right cells and the bars are judged."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.presets import tables
from tests.helpers import chromium


def _write(path: Path, doc: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc))


def _subject(root: Path, name: str, pgi: tuple[float, float, float, float], psnr: tuple[float, float],
             lpips: tuple[float, float], garment: tuple[float, float], train_s: float = 500.0,
             mask_height: float = 0.8) -> None:
    cov, prec, iou, secs = pgi
    _write(root / "data" / "prepared" / name / "meta.json", {"benchmark": {
        "train_mask_height_min": mask_height, "train_mask_height_mean": mask_height + 0.05,
        "scored_frames": {"train": 617, "test_pose": 209, "ood": 39},
        "clips": {"train": ["walk", "run", "jump", "kick", "punch", "dance_a"], "test_pose": ["dance_b", "spin"],
                  "ood": ["spinkick"]}}})
    _write(root / "data" / "canonical" / name / "pgi_metrics.json",
           {"coverage_gaussians": cov, "coverage_template": 0.2, "precision_gaussians": prec, "silhouette_iou": iou,
            "n_gaussians": 1000})
    _write(root / "reports" / "stages" / "nerf4d" / name / "summary.json", {"seconds": {"total": secs}})
    _write(root / "reports" / "stages" / "smad" / name / "summary.json",
           {"train_seconds": train_s, "peak_rss_mb": 3000.0})
    # C0 (smad_c0, the third of evaluate.methods) renders 0.5 dB under SMAD and has no garment error
    for i, method in enumerate(("smad", "lbs", "smad_c0")):
        split = ({"psnr": psnr[i], "lpips_proxy": lpips[i], "garment_error_mm": garment[i]} if i < 2
                 else {"psnr": psnr[0] - 0.5, "lpips_proxy": lpips[0]})
        _write(root / "reports" / "metrics" / name / f"{method}.json",
               {"train": {"psnr": split["psnr"] + 3}, "test_pose": split,
                "protocol": {"splits": ["train", "test_pose"]}})


@pytest.fixture
def cfg(tmp_path):
    c = compose([f"paths.root={tmp_path}"])
    c.presets.subjects = {"tight": compose(["subject=tight"]).subject}
    # the main subject meets every bar; the tight control meets none
    _subject(tmp_path, "skirt_long", (0.96, 0.91, 0.95, 300.0), (32.4, 31.0), (0.004, 0.005), (20.0, 40.0))
    _subject(tmp_path, "tight", (0.80, 0.70, 0.85, 500.0), (30.0, 31.0), (0.006, 0.005), (30.0, 20.0), 1300.0, 0.5)
    return c


def test_tables_hold_every_subject_and_judge_the_bars(cfg):
    tables.run(cfg)
    out = Path(cfg.paths.root) / "reports" / "presets"
    pgi = pd.read_csv(out / "pgi.csv").set_index("subject")
    assert list(pgi.index) == ["skirt_long", "tight"]
    assert pgi.loc["skirt_long", "coverage"] == 0.96 and pgi.loc["tight", "nerf4d_seconds"] == 500.0
    for bar in ("coverage", "precision", "silhouette_iou", "nerf4d_seconds"):
        assert pgi.loc["skirt_long", f"{bar}_met"] and not pgi.loc["tight", f"{bar}_met"], bar
    bench = pd.read_csv(out / "benchmark.csv").set_index("subject")
    assert bench.loc["skirt_long", "train_scored_frames"] == 617 and bench.loc["tight", "train_clips"] == 6
    assert bench.loc["skirt_long", "train_mask_height_min_met"] and not bench.loc["tight", "train_mask_height_min_met"]
    assert bench.loc["tight", "test_pose_scored_frames_met"]
    methods = pd.read_csv(out / "methods.csv").set_index(["subject", "split"])
    main, tight = methods.loc[("skirt_long", "test_pose")], methods.loc[("tight", "test_pose")]
    assert main["psnr_gain"] == pytest.approx(1.4) and main["bar_met"] and not main["control"]
    assert tight["psnr_gain"] == pytest.approx(-1.0) and not tight["bar_met"] and tight["control"]
    assert main["budget_met"] and not tight["budget_met"]
    assert pd.isna(methods.loc[("skirt_long", "train"), "bar_met"])  # judged on test_pose only
    assert methods.loc[("skirt_long", "train"), "psnr_smad"] == pytest.approx(35.4)
    # every method of evaluate.methods has its columns; the gain over each further one beside the bar's
    assert main["psnr_smad_c0"] == pytest.approx(31.9) and main["psnr_gain_over_smad_c0"] == pytest.approx(0.5)
    assert pd.isna(main["garment_error_mm_smad_c0"]) and main["garment_error_mm_lbs"] == 40.0
    assert "psnr_gain_over_lbs" not in methods.columns  # the second method's gain is psnr_gain
    page = (out / "index.html").read_text()
    assert 'id="pgi"' in page and 'id="methods"' in page and 'id="benchmark"' in page and "http" not in page
    assert "smad against lbs and smad_c0, per split" in page


def test_a_lower_lpips_proxy_and_garment_error_are_part_of_the_bar(cfg, tmp_path):
    _subject(tmp_path, "skirt_long", (0.96, 0.91, 0.95, 300.0), (33.0, 31.0), (0.005, 0.005), (20.0, 40.0))
    rows = tables.build_tables(cfg)["methods"].set_index(["subject", "split"])
    assert not rows.loc[("skirt_long", "test_pose"), "bar_met"]  # an equal LPIPS proxy is not lower


def test_a_missing_file_is_named_and_leaves_no_tables(cfg, tmp_path):
    (tmp_path / "reports" / "metrics" / "tight" / "lbs.json").unlink()
    with pytest.raises(SmagaError, match=r"metrics/tight/lbs.json: missing"):
        tables.run(cfg)
    assert not (tmp_path / "reports" / "presets").exists()


def test_the_main_subject_as_a_preset_is_refused(cfg):
    cfg.presets.subjects["skirt_long"] = compose([]).subject
    with pytest.raises(SmagaError, match="'skirt_long' is also the main subject"):
        tables.build_tables(cfg)


def test_page_renders_both_tables_in_headless_chromium(cfg, tmp_path):
    tables.run(cfg)
    page = tmp_path / "reports" / "presets" / "index.html"
    dom = chromium("--dump-dom", page.resolve().as_uri(), profile=tmp_path / "profile").stdout
    pgi = dom[dom.index('<table id="pgi"'):dom.index("</table>", dom.index('<table id="pgi"'))]
    methods = dom[dom.index('<table id="methods"'):]
    assert pgi.count("<tr>") == 1 + 2  # a header and one line per subject
    assert methods[:methods.index("</table>")].count("<tr>") == 1 + 2 * 2  # two splits each
    assert "<td>yes</td>" in pgi and "<td>no</td>" in pgi
