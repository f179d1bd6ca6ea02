"""Every config composes and validates; typos and bad values fail at composition; params.yaml matches conf/."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import pytest
import yaml

from smaga.config import ConfigError, SmagaConfig, compose, conf_dir, load_params, to_yaml
from smaga.errors import SmagaError
from tests.helpers import REPO


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (conf_dir() / group).glob("*.yaml"))


@pytest.mark.parametrize("profile", _options("profile"))
@pytest.mark.parametrize("subject", _options("subject"))
def test_every_subject_and_profile_composes(subject, profile):
    # `custom` (user data) has no name of its own: the user gives one
    named = ["subject.name=mine"] if subject == "custom" else []
    cfg = compose([f"subject={subject}", f"profile={profile}", *named])
    assert cfg.subject.name == ("mine" if named else subject)
    assert cfg.profile.name == profile


def test_every_group_option_composes():
    groups = [p.name for p in conf_dir().iterdir() if p.is_dir()]
    assert {"subject", "profile", "synth", "paths"} <= set(groups)
    for group in groups:
        for option in _options(group):
            compose([f"{group}={option}", *(["subject.name=mine"] if option == "custom" else [])])


def test_profiles_scale_the_stages():
    tiny, default = compose(["profile=tiny"]), compose([])
    assert tiny.synth.resolution < default.synth.resolution == 256


@pytest.mark.parametrize(
    "override, message",
    [
        ("+synth.resoluton=64", "resoluton"),  # a typo'd key
        ("synth.resolution=big", "synth.resolution"),  # a wrong type
        ("subject=nosuch", "subject/nosuch"),  # an unknown preset
    ],
)
def test_bad_overrides_fail_at_composition(override, message):
    with pytest.raises(ConfigError, match=message):
        compose([override])


# a bad value of every group with a check() of its own, and the key the one-line error names
BAD_VALUES = [
    ("graph.k=0", "graph.k"),
    ("graph.n_nodes=1", "graph.n_nodes"),
    ("smad.tau_v=-1", "smad.tau_v"),
    ("smad.deformer=cnn", "smad.deformer"),
    ("smad.train.window_end=0", "smad.train.window_start, window_end"),
    ("smad.model.latent=0", "smad.model.latent"),
    ("evaluate.mask_mode=everything", "evaluate.mask_mode"),
    ("lbs.train.iterations=0", "lbs.train.iterations"),
    ("render.backend=opengl", "render.backend"),
    ("distill.carve_fraction=0", "distill.carve_fraction"),
    ("extract.stride=0", "extract.stride"),
    ("extract.source=kinect", "extract.source"),
    ("report.anim_fps=0", "report.anim_fps"),
    ("ablations.row=Z9", "ablations.row"),
    ("ablations.rows.C1.paper_nodes=0", "ablations.rows.C1.paper_nodes"),
    ("threads=-1", "threads"),
]


@pytest.mark.parametrize("override, key", BAD_VALUES)
def test_bad_values_fail_at_composition_naming_the_key(override, key):
    with pytest.raises(ConfigError, match=key) as err:
        compose([override])
    assert "\n" not in str(err.value)


def _checked_groups() -> list[str]:
    """The fields of SmagaConfig whose dataclass has a check() (default_factory is the dataclass itself)."""
    return [f.name for f in dataclasses.fields(SmagaConfig) if callable(getattr(f.default_factory, "check", None))]


def test_every_group_check_runs_at_composition(monkeypatch):
    """validate calls check() of every group whose dataclass has one, those added later included."""
    groups = _checked_groups()
    assert {"graph", "smad", "evaluate", "lbs", "render", "distill", "extract", "report", "ablations"} <= set(groups)
    for group in groups:
        cls = type(getattr(SmagaConfig(), group))

        def boom(self, group=group):
            raise SmagaError("boom\nsecond line")

        with monkeypatch.context() as m:
            m.setattr(cls, "check", boom)
            with pytest.raises(ConfigError, match=rf"key '{group}': boom$"):
                compose([])


def test_params_yaml_has_not_drifted():
    committed = (REPO / "params.yaml").read_text()
    assert committed == to_yaml(compose([])), "params.yaml drifted from conf/: run `make params`"


def test_load_params_validates(tmp_path):
    bad = tmp_path / "params.yaml"
    doc = yaml.safe_load((REPO / "params.yaml").read_text())
    doc["synth"]["n_test_viewz"] = 3
    bad.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match="n_test_viewz"):
        load_params(bad)
    assert load_params(REPO / "params.yaml", ["synth.resolution=64"]).synth.resolution == 64


@pytest.mark.parametrize("option", sorted(p.stem for p in (conf_dir() / "smad").glob("*.yaml") if p.stem != "default"))
def test_a_group_option_over_params_is_hydra_s_composition(option):
    """`smaga train-smad --params params.yaml smad=c0` (the main pipeline's C0 stage) composes what Hydra does."""
    assert load_params(REPO / "params.yaml", [f"smad={option}"]) == compose([f"smad={option}"])


def test_a_group_option_over_params_keeps_the_params_edits():
    cfg = load_params(REPO / "params.yaml", ["smad=c0", "smad.train.iterations=7"])
    assert cfg.smad.deformer == "none" and cfg.smad.train.iterations == 7
    with pytest.raises(ConfigError, match=r"conf/smad/c9.yaml: no option 'c9' of group 'smad'"):
        load_params(REPO / "params.yaml", ["smad=c9"])


def test_cli_reports_bad_config_in_one_line():
    proc = subprocess.run(
        [sys.executable, "-m", "smaga.cli", "params", "synth.resolution=big"], capture_output=True, text=True
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "synth.resolution" in lines[0]


def test_dvc_exp_run_composition_validates(tmp_path):
    """`dvc exp run -S ...` composes conf/ itself (without importing smaga): its params.yaml must validate."""
    from dvc.utils.hydra import compose_and_dump

    out = tmp_path / "params.yaml"
    compose_and_dump(out, str(conf_dir()), None, "config", str(REPO), ["synth.resolution=96", "subject=dress"])
    cfg = load_params(out)
    assert cfg.synth.resolution == 96 and cfg.subject.name == "dress"
    assert cfg == compose(["synth.resolution=96", "subject=dress"])
