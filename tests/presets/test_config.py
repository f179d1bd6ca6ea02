"""The presets group composes every preset whole, and `--preset` swaps it in for `subject` before anything runs."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from smaga.config import ConfigError, compose, load_params
from tests.helpers import REPO


def test_every_preset_is_its_subject_config_composed_whole():
    cfg = compose([])
    assert list(cfg.presets.subjects) == ["skirt_short", "dress", "tight"]
    for name, preset in cfg.presets.subjects.items():
        assert preset == compose([f"subject={name}"]).subject
    assert cfg.subject.name not in cfg.presets.subjects  # the main subject runs in the main pipeline


def test_preset_replaces_the_subject_and_overrides_apply_after(tmp_path):
    params = REPO / "params.yaml"
    cfg = load_params(params, ["subject.garment.flare=2.5"], preset="dress")
    assert cfg.subject.name == "dress" and cfg.subject.garment.flare == 2.5
    assert cfg.subject.garment.kind == compose(["subject=dress"]).subject.garment.kind
    assert cfg.nerf4d == load_params(params).nerf4d  # only the subject changes


def test_unknown_preset_names_the_file_and_the_known_ones():
    with pytest.raises(ConfigError, match=r"params.yaml: no preset 'robe' .*skirt_short, dress, tight"):
        load_params(REPO / "params.yaml", preset="robe")


def test_a_preset_whose_name_differs_from_its_key_fails_validation(tmp_path):
    doc = yaml.safe_load((REPO / "params.yaml").read_text())
    doc["presets"]["subjects"]["dress"]["name"] = "robe"
    bad = tmp_path / "params.yaml"
    bad.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match="presets.subjects.dress.*'robe'"):
        load_params(bad)


@pytest.mark.parametrize("args, message", [
    (["prepare", "--preset", "dress"], "--preset needs --params"),
    (["prepare", "--params", "params.yaml", "--preset"], "--preset needs a value"),
    (["prepare", "--params", "params.yaml", "--preset", "robe"], "no preset 'robe'"),
])
def test_cli_preset_errors_are_one_line(args, message):
    proc = subprocess.run([sys.executable, "-m", "smaga.cli", *args], cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
