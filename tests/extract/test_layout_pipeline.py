"""ZJU-MoCap and PeopleSnapshot fixtures, written in their own formats, through every stage to the report.

The fixtures' SMPL model is a 40-vertex fake with SMPL's skeleton (tests/extract/layouts.py), so this proves the
path (extract, the SMPL template, PGI, SMAD, C0, LBS, evaluate without ground truth, the report), not quality.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.stages import run_stage
from tests.extract.layouts import fake_smpl_model, ring_cameras, write_zju
from tests.extract.test_datasets import write_people_snapshot

STAGES = ("prepare", "template", "nerf4d", "distill", "graph", "train-smad", "train-smad smad=c0", "train-lbs",
          "evaluate", "report")


def _run_all(root: Path, overrides: list[str]) -> None:
    for entry in STAGES:
        verb, *group = entry.split()
        run_stage(verb, compose(["profile=tiny", f"paths.root={root}", "subject=custom", "subject.name=s",
                                 "threads=1", *overrides, *group]))


@pytest.mark.parametrize("layout", ["zju_mocap", "people_snapshot"])
def test_a_dataset_layout_runs_through_every_stage_without_ground_truth(layout, tmp_path: Path):
    model = fake_smpl_model(tmp_path / "SMPL_NEUTRAL.pkl")
    if layout == "zju_mocap":
        write_zju(tmp_path / "in", ring_cameras(23, 24), 12, {0: list(range(12)), **{c: [0] for c in range(1, 23)}})
        extra = []
    else:
        write_people_snapshot(tmp_path / "in", 12)
        extra = ["extract.split=custom", "extract.holdout=0.25"]
    overrides = [f"extract.source={layout}", f"extract.input={tmp_path / 'in'}", f"extract.poses.smpl_model={model}",
                 "extract.resolution=24", "extract.allow_pickle=true", *extra]
    _run_all(tmp_path, overrides)
    assert not (tmp_path / "data" / "prepared" / "s" / "gt").exists()
    assert json.loads((tmp_path / "data" / "template" / "s" / "fit.json").read_text())["source"] == "smpl"
    for method in ("smad", "smad_c0", "lbs"):
        doc = json.loads((tmp_path / "reports" / "metrics" / "s" / f"{method}.json").read_text())
        assert doc["protocol"]["geometry"] == "no ground truth" and "train" in doc
    assert 'id="not-measured"' in (tmp_path / "reports" / "index.html").read_text()


def test_without_the_smpl_model_a_layout_stops_at_extract(tmp_path: Path):
    write_people_snapshot(tmp_path / "in", 4)
    with pytest.raises(SmagaError, match="extract.poses.smpl_model is empty"):
        _run_all(tmp_path, ["extract.source=people_snapshot", f"extract.input={tmp_path / 'in'}",
                            "extract.split=custom", "extract.allow_pickle=true"])
    assert not (tmp_path / "data").exists() or not any((tmp_path / "data").rglob("*.png"))
