"""The root structured config: one field per stage group, each schema kept next to its stage's code.

Hydra composes `conf/` (pure YAML, so `dvc exp run` can compose it without importing smaga); every entry
point then merges the result into `SmagaConfig`, so an unknown key or a wrong type fails before any work.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml
from omegaconf import MISSING, DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from smaga.errors import SmagaError
from smaga.ablations.config import AblationsConfig
from smaga.animate.config import AnimateConfig
from smaga.distill.config import DistillConfig
from smaga.evaluate.config import EvaluateConfig
from smaga.extract.config import ExtractConfig
from smaga.graph.config import GraphConfig
from smaga.lbs.config import LbsConfig
from smaga.nerf4d.config import NeRF4DConfig
from smaga.paths import PathsConfig
from smaga.presets.config import PresetsConfig
from smaga.render.config import RenderConfig
from smaga.report.config import ReportConfig
from smaga.smad.config import SmadConfig
from smaga.synth.config import SubjectConfig, SynthConfig
from smaga.template.config import TemplateConfig


@dataclass
class ProfileConfig:
    """Which size of run this is; the profile files also override fields of the stage groups."""

    name: str = MISSING  # tiny (CI, seconds per stage) | default (2-core CPU, 128^2) | paper (GPU scale)


@dataclass
class SmagaConfig:
    seed: int = 0  # every random choice of every stage derives from this
    device: str = "cpu"  # torch device of the training stages; CPU is the default everywhere
    threads: int = 0  # torch intra-op threads; 0 = the CPUs the job may use (smaga.runtime.resolve_threads)
    paths: PathsConfig = field(default_factory=PathsConfig)
    profile: ProfileConfig = field(default_factory=ProfileConfig)
    subject: SubjectConfig = field(default_factory=SubjectConfig)
    synth: SynthConfig = field(default_factory=SynthConfig)
    extract: ExtractConfig = field(default_factory=ExtractConfig)
    nerf4d: NeRF4DConfig = field(default_factory=NeRF4DConfig)
    distill: DistillConfig = field(default_factory=DistillConfig)
    template: TemplateConfig = field(default_factory=TemplateConfig)
    lbs: LbsConfig = field(default_factory=LbsConfig)
    graph: GraphConfig = field(default_factory=GraphConfig)
    smad: SmadConfig = field(default_factory=SmadConfig)
    evaluate: EvaluateConfig = field(default_factory=EvaluateConfig)
    report: ReportConfig = field(default_factory=ReportConfig)
    render: RenderConfig = field(default_factory=RenderConfig)
    ablations: AblationsConfig = field(default_factory=AblationsConfig)
    presets: PresetsConfig = field(default_factory=PresetsConfig)
    animate: AnimateConfig = field(default_factory=AnimateConfig)


class ConfigError(SmagaError):
    """A config that does not match the schema; the message names the key and the problem."""


def conf_dir() -> Path:
    """The `conf/` tree of the checkout this package was installed from (editable install)."""
    path = Path(__file__).resolve().parents[2] / "conf"
    if not (path / "config.yaml").is_file():
        raise ConfigError(f"{path}/config.yaml: not found; smaga must be installed editable from its repo")
    return path


def validate(cfg: DictConfig | dict[str, Any], source: str = "config") -> SmagaConfig:
    """Merge a composed config into the schema and return the typed object.

    Raises ConfigError naming the offending key when a key is unknown, a type is wrong or a value is missing,
    and when a stage config's own `check()` rejects a value (every group whose dataclass has one), so a bad
    value fails at composition rather than minutes into a stage.
    """
    raw = OmegaConf.create(cfg) if isinstance(cfg, dict) else cfg
    raw = OmegaConf.masked_copy(raw, [k for k in raw.keys() if k != "hydra"]) if "hydra" in raw else raw
    try:
        merged = OmegaConf.merge(OmegaConf.structured(SmagaConfig), raw)
        obj = OmegaConf.to_object(merged)
    except OmegaConfBaseException as err:
        key = getattr(err, "full_key", None) or "?"
        msg = str(err).splitlines()[0]
        raise ConfigError(f"{source}: key '{key}': {msg}") from None
    assert isinstance(obj, SmagaConfig)
    check_groups(obj, source)
    for key, preset in obj.presets.subjects.items():  # the name is the folder every stage writes under
        try:
            preset.check()
        except SmagaError as err:
            raise ConfigError(f"{source}: key 'presets.subjects.{key}': {err}") from None
        if preset.name != key:
            raise ConfigError(f"{source}: key 'presets.subjects.{key}': subject name '{preset.name}' differs from"
                              f" its preset key '{key}'")
    return obj


def check_groups(cfg: SmagaConfig, source: str = "config") -> None:
    """Run `check()` of every group of cfg whose dataclass has one; ConfigError (one line, naming the key)."""
    if cfg.threads < 0:
        raise ConfigError(f"{source}: key 'threads': {cfg.threads} < 0 (0 = the CPUs the job may use)")
    if Path(cfg.paths.root).exists() and not Path(cfg.paths.root).is_dir():
        raise ConfigError(f"{source}: key 'paths.root': {cfg.paths.root} is a file, not a folder for the outputs")
    for f in fields(cfg):
        check = getattr(getattr(cfg, f.name), "check", None)
        if not callable(check):
            continue
        try:
            check()
        except SmagaError as err:
            msg = str(err).splitlines()[0] if str(err) else type(err).__name__
            # the stages' checks name their key ("smad.tau_v: -1 < 0"); name the group where one does not
            named = msg.startswith(f"{f.name}.") or f"'{f.name}." in msg or f" {f.name}." in msg
            raise ConfigError(f"{source}: {msg}" if named else f"{source}: key '{f.name}': {msg}") from None


def to_yaml(cfg: SmagaConfig) -> str:
    """The params.yaml text of a config: what `make params` writes and DVC tracks."""
    return OmegaConf.to_yaml(OmegaConf.structured(cfg), resolve=True)


def compose(overrides: list[str] | tuple[str, ...] = ()) -> SmagaConfig:
    """Compose `conf/` with Hydra's compose API (tests, `smaga params`) and validate it."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    from hydra.errors import HydraException

    source = f"conf/ with overrides {list(overrides)}"
    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = hydra_compose(config_name="config", overrides=list(overrides))
    except (HydraException, OmegaConfBaseException) as err:
        raise ConfigError(f"{source}: {str(err).splitlines()[0]}") from None
    return validate(cfg, source=source)


def load_params(path: str | Path, overrides: list[str] | tuple[str, ...] = (),
                preset: str | None = None) -> SmagaConfig:
    """Read a composed params file (what `dvc repro` runs stages from), apply overrides, validate.

    preset: a key of `presets.subjects` whose subject config replaces `subject` before the overrides apply
    (the preset pipeline, pipelines/presets/dvc.yaml).
    overrides: dotted `key=value`s, or `group=option` (as Hydra's): conf/<group>/<option>.yaml merged over the
    params' group, so a variant (`smad=c0`) keeps every edit made to the params (`dvc exp run -S ...`).
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: params file not found (run `make params`)")
    groups = [o for o in overrides if "." not in o.split("=", 1)[0] and (conf_dir() / o.split("=", 1)[0]).is_dir()]
    dotted = [o for o in overrides if o not in groups]
    try:
        raw = OmegaConf.load(path)
        if preset is not None:
            known = list(OmegaConf.select(raw, "presets.subjects", default={}) or {})
            if preset not in known:
                raise ConfigError(f"{path}: no preset '{preset}' under presets.subjects"
                                  f" (known: {', '.join(known) or 'none'})")
            raw.subject = raw.presets.subjects[preset]
        for override in groups:
            group, option = override.split("=", 1)
            raw[group] = OmegaConf.merge(raw[group], _group_option(group, option))
        if dotted:
            raw = OmegaConf.merge(raw, OmegaConf.from_dotlist(dotted))
    except OmegaConfBaseException as err:
        raise ConfigError(f"{path}: {str(err).splitlines()[0]}") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise ConfigError(f"{path}: not valid YAML{where}: {getattr(err, 'problem', None) or err}") from None
    return validate(raw, source=str(path))


def _group_option(group: str, option: str) -> DictConfig:
    """conf/<group>/<option>.yaml without its defaults list: the keys it sets over the group's default."""
    file = conf_dir() / group / f"{option}.yaml"
    if not file.is_file():
        known = sorted(p.stem for p in file.parent.glob("*.yaml"))
        raise ConfigError(f"{file}: no option '{option}' of group '{group}' (known: {', '.join(known)})")
    doc = OmegaConf.load(file)
    defaults = list(doc.pop("defaults", []))
    if any(d not in ("default", "_self_") for d in defaults):
        raise ConfigError(f"{file}: defaults {defaults}: a params override takes an option over 'default' only")
    return doc
