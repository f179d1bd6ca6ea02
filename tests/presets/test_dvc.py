"""pipelines/presets/dvc.yaml is the root dvc.yaml run per preset: every stage is its twin, renamed, and no more."""

from __future__ import annotations

import pytest
import yaml

from tests.helpers import REPO

MAIN = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
PRESETS = yaml.safe_load((REPO / "pipelines" / "presets" / "dvc.yaml").read_text())["stages"]
PER_SUBJECT = [s for s in MAIN if s not in ("evaluate", "report")]


def _as_preset(value):
    """A main stage's text as the preset pipeline spells it."""
    if isinstance(value, dict):
        return {_as_preset(k): _as_preset(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_as_preset(v) for v in value]
    if not isinstance(value, str):
        return value
    if value == "subject":
        return "presets.subjects.${key}"
    return value.replace("${subject.name}", "${key}").replace("subject.name", "presets.subjects.${key}.name")


@pytest.mark.parametrize("name", PER_SUBJECT)
def test_every_per_subject_stage_is_its_main_twin(name):
    main, preset = MAIN[name], PRESETS[name]
    assert preset["foreach"] == "${presets.subjects}" and preset["do"]["wdir"] == "../.."
    do = preset["do"]
    assert do["cmd"] == main["cmd"] + " --preset ${key}"
    for key in ("deps", "params", "outs", "metrics", "plots"):
        assert do.get(key) == _as_preset(main.get(key)), key


def test_evaluate_runs_every_method_of_a_preset_with_the_main_stage_inputs():
    main, do = MAIN["evaluate"]["do"], PRESETS["evaluate"]["do"]
    assert do["cmd"] == "smaga evaluate --params params.yaml --preset ${key}"
    main_deps = [_as_preset(d) for d in main["deps"]]
    assert do["deps"] == [d.replace("/${item}", "") for d in main_deps]
    assert do["params"] == ["presets.subjects.${key}.name", "evaluate.methods"] + main["params"][1:]
    assert do["outs"] == ["${paths.root}/reports/metrics/${key}"]


def test_no_stage_is_missing_or_extra():
    assert set(PRESETS) == set(PER_SUBJECT) | {"evaluate", "preset-tables"}
