"""reports/headline.json: the run's figures `dvc exp show` lists in a row, read from hand-made stage outputs."""

import json
import math

from smaga.paths import PathsConfig
from smaga.report.headline import headline, write_headline


def _write(path, doc):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc))


def _workspace(root):
    metrics = root / "reports" / "metrics" / "s"
    _write(metrics / "smad.json", {"train": {"psnr": 30.0}, "test_pose": {"psnr": 22.5, "lpips_proxy": 0.03,
                                                                       "garment_tracking_mm": 101.0, "lpips": None}})
    _write(metrics / "lbs.json", {"test_pose": {"psnr": 21.0, "garment_tracking_mm": math.nan}})
    _write(root / "data" / "canonical" / "s" / "pgi_metrics.json",
           {"coverage_gaussians": 0.6, "precision_gaussians": 0.8, "silhouette_iou": math.nan})
    return PathsConfig(str(root))


def test_headline_takes_test_pose_and_pgi_figures_and_leaves_out_what_a_run_lacks(tmp_path):
    doc = headline(_workspace(tmp_path), "s", ["smad", "smad_c0", "lbs"])["headline"]
    assert doc["smad"] == {"psnr": 22.5, "lpips_proxy": 0.03, "garment_tracking_mm": 101.0}  # not train's, no None
    assert doc["lbs"] == {"psnr": 21.0}  # NaN left out
    assert "smad_c0" not in doc  # no metrics file
    assert doc["pgi"] == {"coverage": 0.6, "precision": 0.8}
    assert set(doc) == {"smad", "lbs", "pgi"}  # no stage times: they would make the report stale


def test_headline_json_is_flat_per_figure_and_repeats_byte_for_byte(tmp_path):
    paths = _workspace(tmp_path)
    path = write_headline(paths, "s", ["smad", "lbs"])
    first = path.read_bytes()
    assert write_headline(paths, "s", ["smad", "lbs"]).read_bytes() == first
    doc = json.loads(first)
    leaves = [v for m in doc["headline"].values() for v in m.values()]
    assert leaves and all(isinstance(v, float) for v in leaves)


def test_an_empty_workspace_gives_an_empty_headline(tmp_path):
    assert headline(PathsConfig(str(tmp_path)), "s", ["smad"]) == {"headline": {}}
