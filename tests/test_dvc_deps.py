"""Each DVC stage's code deps are the import closure of its verb: an edit reruns exactly the stages it changes.

For every stage of dvc.yaml, pipelines/presets/dvc.yaml and pipelines/ablations/dvc.yaml (a foreach stage
once, its `do:` template), the verb of `cmd` (`smaga <verb> ...`) names a module in the verb registry
(smaga.stages, smaga.cli before issue 30's refactor). Its closure is every smaga module that running it
executes, read statically (tests/helpers/imports.py): imports anywhere in a module (function bodies run when
called), the package `__init__` files Python runs on the way, importlib dispatch tables, the verbs a
module runs through `run_stage`, and what `run_stage` itself runs before every stage (smaga.runtime's
configure_torch: the thread count and determinism flags every stage computes under). The stage's deps under
src/ must cover that closure (a directory dep covers every file under it), and each of them must cover some
module of it.

The closure does not follow smaga.config, smaga.cli or smaga.stages, nor another stage package's `.config`
(nor the package `__init__` run only to reach them). smaga.config composes SmagaConfig from every stage's
schema and the CLI and registry name every stage: followed, they would make each stage depend on all the
others' code. What they give a stage is values, and those reach it as params.yaml (composed by `make params`
from conf/ and the schemas' defaults), of which DVC tracks the keys each stage lists under `params:`; so a
changed default reruns the stages that read it through params.yaml, not through a code dep. What escapes is
a change of validation or dispatch logic in those modules, which the unit tests cover, not the cache.

Non-Python deps under src/ (templates, C++ sources) are not checked: no import reaches them.
"""

from __future__ import annotations

import shlex

import pytest
import yaml

from tests.helpers import REPO
from tests.helpers.imports import (Edge, closure, edges, is_package, lazy_homes, module_file, registry_module,
                                   verb_registry)

PIPELINES = ("dvc.yaml", "pipelines/presets/dvc.yaml", "pipelines/ablations/dvc.yaml")
BOUNDARY = {"smaga.config", "smaga.cli", "smaga.stages"}


def stage_packages() -> set[str]:
    """The packages holding a verb's module (smaga.<package>.<module>); smaga.prepare is a module."""
    mods = [target.split(":")[0].split(".") for target in verb_registry().values()]
    return {parts[1] for parts in mods if len(parts) > 2}


def _package(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 or is_package(module) else None


def stop(edge: Edge) -> bool:
    """The edges a stage's closure does not follow (the module docstring says why)."""
    if edge.target in BOUNDARY:
        return True
    parts = edge.target.split(".")
    return (len(parts) == 3 and parts[2] == "config" and parts[1] in stage_packages()
            and parts[1] != _package(edge.importer))


def runner() -> list[str]:
    """The modules run_stage imports itself (the registry module's own imports past the boundary)."""
    return sorted({e.target for e in edges(registry_module()) if e.kind == "import" and not stop(e)})


def stages() -> list[tuple[str, str, dict]]:
    """(pipeline, stage name, stage body) for every stage; a foreach stage once, by its `do:` template."""
    out = []
    for pipeline in PIPELINES:
        for name, body in yaml.safe_load((REPO / pipeline).read_text())["stages"].items():
            out.append((pipeline, name, body.get("do", body)))
    return out


def verb_module(cmd: str) -> tuple[str, str]:
    argv = shlex.split(cmd)
    assert len(argv) > 1 and argv[0] == "smaga", f"cmd is not `smaga <verb> ...`: {cmd}"
    assert argv[1] in verb_registry(), f"`{argv[1]}` is not a verb of the registry: {cmd}"
    return argv[1], verb_registry()[argv[1]].split(":")[0]


def src_deps(pipeline: str, body: dict) -> list[str]:
    """The stage's deps under src/, relative to the repo root (deps are relative to the stage's wdir)."""
    wdir = (REPO / pipeline).parent / body.get("wdir", ".")
    deps = []
    for dep in body.get("deps", []):
        if "${" in dep:
            continue  # data paths under ${paths.root}
        rel = (wdir / dep).resolve().relative_to(REPO)
        if rel.parts[:1] == ("src",):
            deps.append(rel.as_posix())
    return deps


def covers(dep: str, file: str) -> bool:
    return file == dep or file.startswith(dep.rstrip("/") + "/")


@pytest.mark.parametrize("pipeline,name,body", stages(), ids=[f"{p}:{n}" for p, n, _ in stages()])
def test_code_deps_are_the_import_closure_of_the_verb(pipeline, name, body):
    verb, module = verb_module(body["cmd"])
    chains = closure([module, *runner()], stop)
    run_stage = f"{registry_module()}.run_stage"
    files = {module_file(m).relative_to(REPO).as_posix(): chain if chain[0] == module else [run_stage, *chain]
             for m, chain in chains.items()}
    deps = src_deps(pipeline, body)
    problems = []
    for file, chain in sorted(files.items()):
        if not any(covers(d, file) for d in deps):
            problems.append(f"missing dep {file} (smaga {verb} runs {' -> '.join(chain)})")
    for dep in deps:
        python = dep.endswith(".py") or any((REPO / dep).rglob("*.py"))
        if not (REPO / dep).exists():
            problems.append(f"stale dep {dep}: no such path")
        elif python and not any(covers(dep, f) for f in files):
            problems.append(f"stale dep {dep}: smaga {verb} imports no module under it")
    assert not problems, f"{pipeline}: stage {name}:\n  " + "\n  ".join(problems)


def test_the_closure_follows_dispatch_by_name():
    """The imports the deps rely on are seen: prepare's importlib table, ablate's run_stage verbs, and the
    module a lazy package export comes from (distill reads nerf4d's views through `from smaga.nerf4d import`)."""
    registry = verb_registry()
    distill = closure([registry["distill"].split(":")[0]], stop)
    assert lazy_homes("smaga.nerf4d")["Views"] in distill
    prepare = closure([registry["prepare"].split(":")[0]], stop)
    assert {"smaga.synth.stage", "smaga.extract.stage", "smaga.extract.video"} <= set(prepare)
    ablate = closure([registry["ablate"].split(":")[0]], stop)
    assert {registry[v].split(":")[0] for v in ("graph", "train-smad", "evaluate")} <= set(ablate)
    assert not BOUNDARY & set(ablate), "the registry and the CLI are a boundary"
    assert "smaga.runtime" in runner(), "run_stage configures torch before every stage"
