"""`smaga results`: the README's results table from the metrics files; `--check` fails on a stale README."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys

import pytest

from smaga.errors import SmagaError
from smaga.results import BEGIN, END, main
from tests.helpers import REPO

SUBJECT = "skirt_long"  # the subject of the committed params.yaml
README = f"# smaga\n\nintro\n\n{BEGIN}\nold table\n{END}\n\nafter\n"


def _split(psnr: float, garment: float, ssim: float, proxy: float, error: float) -> dict:
    return {"n_images": 12, "psnr": psnr, "psnr_person": psnr - 10, "psnr_garment": garment, "ssim": ssim,
            "lpips_proxy": proxy, "garment_error_mm": error, "garment_tracking_mm": error + 10, "body_error_mm": 3.0}


def _write_metrics(root) -> None:
    metrics = root / "reports" / "metrics" / SUBJECT
    metrics.mkdir(parents=True)
    for method, split in (("smad", _split(31.04, 16.62, 0.9512, 0.00571, 25.94)),
                          ("lbs", _split(31.071, 16.2, 0.95, 0.0056, 48.26)),
                          ("smad_c0", _split(30.5, 15.0, 0.94, 0.006, 50.0))):
        (metrics / f"{method}.json").write_text(json.dumps({"train": split, "test_pose": split, "protocol": {}}))
    canonical = root / "data" / "canonical" / SUBJECT
    canonical.mkdir(parents=True)
    (canonical / "pgi_metrics.json").write_text(json.dumps(
        {"n_gaussians": 2000, "coverage_gaussians": 0.9361, "precision_gaussians": 0.8744, "silhouette_iou": 0.9125,
         "coverage_template": 0.99}))


def _run(tmp_path, *args: str) -> None:
    main([*args, "--params", str(REPO / "params.yaml"), "--readme", str(tmp_path / "README.md"),
          "--lock", str(tmp_path / "dvc.lock"), f"paths.root={tmp_path}"])


def test_the_table_holds_the_metrics_and_check_fails_on_a_stale_readme(tmp_path, capsys):
    _write_metrics(tmp_path)
    (tmp_path / "README.md").write_text(README)
    with pytest.raises(SmagaError, match="differs from the committed metrics") as err:
        _run(tmp_path, "--check")
    assert "\n" not in str(err.value)
    assert (tmp_path / "README.md").read_text() == README, "--check writes nothing"
    _run(tmp_path)
    text = (tmp_path / "README.md").read_text()
    assert text.startswith("# smaga\n\nintro\n\n" + BEGIN + "\n") and text.endswith(END + "\n\nafter\n")
    assert "old table" not in text and str(tmp_path) not in text  # the files are named relative to paths.root
    rows = [line for line in text.splitlines() if line.startswith("| ")]
    assert rows[0] == ("| method | PSNR | PSNR, person pixels | PSNR, garment pixels | SSIM | LPIPS-proxy | "
                       "garment coverage error | garment tracking error |")
    assert rows[1] == ("| SMAD (`train-smad`, on PGI's Gaussians) | 31.04 dB | 21.04 dB | 16.62 dB | 0.9512 | 0.0057 "
                       "| 25.9 mm | 35.9 mm |")
    assert rows[2].startswith("| C0: ") and "30.50 dB" in rows[2]  # evaluate.methods' order, C0 beside SMAD
    assert rows[3] == ("| LBS baseline (`train-lbs`) | 31.07 dB | 21.07 dB | 16.20 dB | 0.9500 | 0.0056 | 48.3 mm "
                       "| 58.3 mm |")
    assert len(rows) == 4
    assert ("PGI (`distill`, data/canonical/skirt_long/pgi_metrics.json): garment coverage 0.936, precision 0.874,"
            " silhouette IoU 0.912.") in text
    _run(tmp_path, "--check")  # now current
    assert "matches" in capsys.readouterr().out


def test_a_missing_value_and_the_lock(tmp_path):
    _write_metrics(tmp_path)
    path = tmp_path / "reports" / "metrics" / SUBJECT / "lbs.json"
    doc = json.loads(path.read_text())
    del doc["test_pose"]["psnr_garment"]
    doc["test_pose"]["ssim"] = float("nan")
    path.write_text(json.dumps(doc))
    (tmp_path / "README.md").write_text(README)
    _run(tmp_path)
    rows = [line for line in (tmp_path / "README.md").read_text().splitlines() if line.startswith("| ")]
    assert rows[3] == "| LBS baseline (`train-lbs`) | 31.07 dB | 21.07 dB | — | — | 0.0056 | 48.3 mm | 58.3 mm |"
    # a file dvc.lock records must be the locked output
    md5 = hashlib.md5(path.read_bytes()).hexdigest()
    lock = {"schema": "2.0", "stages": {"evaluate@lbs": {"outs": [
        {"path": f"reports/metrics/{SUBJECT}/lbs.json", "hash": "md5", "md5": md5}]}}}
    (tmp_path / "dvc.lock").write_text(json.dumps(lock))
    _run(tmp_path, "--check")
    lock["stages"]["evaluate@lbs"]["outs"][0]["md5"] = "0" * 32
    (tmp_path / "dvc.lock").write_text(json.dumps(lock))
    with pytest.raises(SmagaError, match=r"lbs.json: its md5 is not the one dvc.lock records"):
        _run(tmp_path, "--check")


@pytest.mark.parametrize("broken, message", [
    ("reports/metrics/skirt_long/lbs.json", r"reports/metrics/skirt_long/lbs.json: missing"),
    ("reports/metrics/skirt_long/smad_c0.json", r"reports/metrics/skirt_long/smad_c0.json: missing"),
    ("data/canonical/skirt_long/pgi_metrics.json", r"pgi_metrics.json: missing"),
    ("markers", r"README.md: needs one `<!-- results:begin -->` line"),
])
def test_a_missing_file_or_marker_is_a_one_line_error_naming_it(tmp_path, broken, message):
    _write_metrics(tmp_path)
    (tmp_path / "README.md").write_text(README if broken != "markers" else "# smaga\n")
    if broken != "markers":
        (tmp_path / broken).unlink()
    with pytest.raises(SmagaError, match=message) as err:
        _run(tmp_path)
    assert "\n" not in str(err.value)


def test_the_cli_exits_2_with_one_line(tmp_path):
    (tmp_path / "README.md").write_text(README)
    proc = subprocess.run([sys.executable, "-m", "smaga.cli", "results", "--check", "--readme",
                           str(tmp_path / "README.md"), f"paths.root={tmp_path}"],
                          cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "smad.json: missing" in lines[0], proc.stderr


def test_readme_results_are_current():
    """The README's table is the committed metrics' (fails until the metrics files and the README's markers
    are committed: the metrics are DVC outputs of a full `dvc repro`)."""
    main(["--check", "--params", str(REPO / "params.yaml"), "--readme", str(REPO / "README.md"),
          "--lock", str(REPO / "dvc.lock"), f"paths.root={REPO}"])
