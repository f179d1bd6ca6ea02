"""The import rule of src/smaga: a stage package is used by others only through its public API.

A stage package is one the verb registry names (synth, extract, nerf4d, distill, graph, smad, lbs, evaluate,
report, ablations, presets). A module outside stage package Y imports Y only as `from smaga.Y import name`,
a name Y's `__init__` lists in `__all__` (its public API), or `from smaga.Y.config import ...` (schemas are
public); never Y.stage, Y.train or another submodule, so a stage can rework its insides without breaking
another. smaga.render is imported through its `__init__` (or its .config) alone, and no module imports
smaga.cli: the CLI is the front end, stages reach each other through smaga.stages (`run_stage`). The rule
holds for every module, smaga.bench, smaga.experiments and the shared libraries included. Imports inside
functions and under `if TYPE_CHECKING:` count: they name what a module depends on.
"""

from __future__ import annotations

import functools
import importlib

import pytest

from tests.helpers.imports import Edge, all_modules, edges, module_file, verb_registry

PUBLIC_ONLY = {"render"}  # shared libraries with internals of their own (leading-underscore modules)


@functools.cache
def stage_packages() -> frozenset[str]:
    mods = [target.split(":")[0].split(".") for target in verb_registry().values()]
    return frozenset(parts[1] for parts in mods if len(parts) > 2)


def package_of(module: str) -> str:
    """smaga.nerf4d.train -> nerf4d; a top-level module is its own package (smaga.prepare -> prepare)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


@functools.cache
def public_names(package: str) -> frozenset[str] | None:
    """smaga.<package>.__all__ (None when it has none); imported, since a lazy package computes it."""
    names = getattr(importlib.import_module(f"smaga.{package}"), "__all__", None)
    return None if names is None else frozenset(names)


def violations(edge: Edge) -> list[str]:
    where = f"{edge.importer} line {edge.line}: imports {edge.target}"
    if edge.target == "smaga.cli" and edge.importer != "smaga.cli":
        return [f"{where} (the CLI is the front end; run a stage through smaga.stages)"]
    owner, parts = package_of(edge.target), edge.target.split(".")
    if owner == package_of(edge.importer) or not (owner in stage_packages() or owner in PUBLIC_ONLY):
        return []
    if len(parts) == 3 and parts[2] == "config":
        return []
    if len(parts) > 2:
        return [f"{where}, an internal module of smaga.{owner} (use its public API, `from smaga.{owner} import`)"]
    public = public_names(owner)
    if public is None:
        return [f"{where}: smaga.{owner}/__init__.py has no __all__ (its public API)"]
    hidden = sorted(set(edge.names) - public - {"*"})
    return [f"{where} names {hidden}, not in smaga.{owner}.__all__"] if hidden else []


@pytest.mark.parametrize("module", all_modules())
def test_a_module_imports_other_stages_through_their_public_api(module):
    found = [v for edge in edges(module, type_checking=True) if edge.kind == "import" for v in violations(edge)]
    assert not found, "\n".join(found)


def test_the_rule_reads_the_kinds_of_import_it_forbids():
    """The checker itself: a submodule named by either import form, a name outside __all__, the CLI."""
    stage = sorted(stage_packages())[0]
    internal = Edge("smaga.bench.x", f"smaga.{stage}.stage", 1, "import")
    assert violations(internal) and violations(Edge("smaga.bench.x", "smaga.cli", 1, "import"))
    assert not violations(Edge("smaga.bench.x", f"smaga.{stage}.config", 1, "import"))
    assert not violations(Edge(f"smaga.{stage}.a", f"smaga.{stage}.b", 1, "import"))
    assert violations(Edge("smaga.bench.x", "smaga.render._backend", 1, "import"))
    assert violations(Edge("smaga.bench.x", "smaga.render", 1, "import", ("not_public",)))
    assert not violations(Edge("smaga.bench.x", "smaga.render", 1, "import", ("render", "RenderConfig")))


def _type_checking_imports(package: str) -> list[tuple[str, str, str]]:
    """(exported name, home module, attribute) of each import under a package `__init__`'s `if TYPE_CHECKING:`."""
    import ast

    tree = ast.parse(module_file(f"smaga.{package}").read_text())
    blocks = [n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", "") == "TYPE_CHECKING"]
    return [(a.asname or a.name, imp.module, a.name) for block in blocks for imp in block.body
            if isinstance(imp, ast.ImportFrom) for a in imp.names]


@pytest.mark.parametrize("package", sorted(stage_packages() | PUBLIC_ONLY))
def test_a_lazy_public_api_exports_what_its_type_checking_imports_name(package):
    """smaga._lazy: a package's `__getattr__` table and the imports type checkers (and the deps test) read agree."""
    pkg = importlib.import_module(f"smaga.{package}")
    declared = _type_checking_imports(package)
    if not hasattr(pkg, "__getattr__"):
        assert not declared, f"smaga.{package} declares lazy names but has no __getattr__"
        return
    eager = {name for name in pkg.__all__ if name in vars(pkg) and name not in {d[0] for d in declared}}
    assert {d[0] for d in declared} | eager == set(pkg.__all__), f"smaga.{package}.__all__"
    for name, home, attr in declared:
        assert getattr(pkg, name) is getattr(importlib.import_module(home), attr), f"smaga.{package}.{name}"
    with pytest.raises(AttributeError, match="no attribute"):
        getattr(pkg, "not_exported")


def test_no_stage_reaches_another_stage_s_training_or_stage_module():
    """A public name may live in a stage's training loop (the experiments retrain the 4D NeRF through it), but no
    other stage imports one: a training loop is not a library."""
    from tests.helpers.imports import lazy_homes

    loops = ("stage", "train", "training")
    found = []
    for module in all_modules():
        if package_of(module) not in stage_packages():
            continue
        for edge in edges(module, type_checking=True):
            owner = package_of(edge.target)
            if edge.kind != "import" or owner == package_of(module) or owner not in stage_packages():
                continue
            homes = lazy_homes(f"smaga.{owner}") if edge.target == f"smaga.{owner}" else {}
            found += [f"{module} line {edge.line}: {name} from {homes[name]}" for name in edge.names
                      if homes.get(name, "").rsplit(".", 1)[-1] in loops]
            if edge.target.rsplit(".", 1)[-1] in loops:
                found.append(f"{module} line {edge.line}: {edge.target}")
    assert found == [], "\n".join(found)
