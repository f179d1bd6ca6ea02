"""The static import graph of smaga's own modules, read with ast (nothing is imported but the verb registry).

An edge is every `import smaga...` / `from smaga... import ...` (relative ones too) anywhere in a module,
function bodies included since they run when called; `if TYPE_CHECKING:` bodies are left out since they never
run. `from smaga.a import b` names the submodule smaga.a.b when there is one, and the module a lazy package
export comes from when smaga.a's `__getattr__` imports it on first access (`lazy_homes`). Two kinds of
dynamic import are read too, as edges of kind "string" and "verb": a string constant that is exactly a smaga
module path ("smaga.synth.stage", or "smaga.x.y:function") is what importlib dispatch tables hold
(prepare.KINDS, extract's READERS); and a module that imports from the verb registry (`run_stage`) runs the
verbs whose names it spells as string constants (ablations' ROW_STAGES), which resolve through the registry.
"""

from __future__ import annotations

import ast
import functools
import importlib
import re
from collections import deque
from dataclasses import dataclass
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"
MODULE_PATH = re.compile(r"smaga(\.\w+)+(:\w+)?")
# where the verb registry lives: smaga.stages after the refactor of issue 30, smaga.cli before it
REGISTRY_MODULES = ("smaga.stages", "smaga.cli")


@dataclass(frozen=True)
class Edge:
    importer: str  # the module whose code imports
    target: str  # the smaga module it imports (a module or package that exists)
    line: int
    kind: str  # "import" (a statement), "lazy" (a package's lazy export), "string" (a module path constant),
    # "verb" (a run_stage verb); "string" and "verb" run when their function runs, the others on import
    names: tuple[str, ...] = ()  # `from target import names` (names that are not submodules)


def module_file(name: str) -> Path | None:
    """src/smaga/a/b.py or src/smaga/a/b/__init__.py for smaga.a.b, None when neither exists."""
    base = SRC.joinpath(*name.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def module_name(path: Path) -> str:
    parts = path.resolve().relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_package(name: str) -> bool:
    path = module_file(name)
    return path is not None and path.name == "__init__.py"


def all_modules() -> list[str]:
    return sorted(module_name(p) for p in (SRC / "smaga").rglob("*.py"))


def parents(name: str) -> list[str]:
    """The packages Python executes before `name`: smaga, smaga.a for smaga.a.b."""
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


@functools.cache
def registry_module() -> str:
    """The module that defines the verb registry STAGES (smaga.cli re-exports it after the refactor)."""
    for name in REGISTRY_MODULES:
        path = module_file(name)
        if path is None:
            continue
        for node in ast.parse(path.read_text()).body:
            targets = node.targets if isinstance(node, ast.Assign) else [getattr(node, "target", None)]
            if any(isinstance(t, ast.Name) and t.id == "STAGES" for t in targets):
                return name
    raise AssertionError(f"no STAGES defined in any of {REGISTRY_MODULES}")


@functools.cache
def verb_registry() -> dict[str, str]:
    """verb -> "module:function", from wherever the registry lives now."""
    return dict(importlib.import_module(registry_module()).STAGES)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _nodes(tree: ast.AST, type_checking: bool):
    """Every node, but those under `if TYPE_CHECKING:` unless `type_checking` (their `else:` runs: kept)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        if not type_checking and isinstance(node, ast.If) and _is_type_checking(node.test):
            todo.extend(node.orelse)
        else:
            todo.extend(ast.iter_child_nodes(node))


@functools.cache
def lazy_homes(package: str) -> dict[str, str]:
    """name -> the module a package's `__getattr__` imports it from, read off its `if TYPE_CHECKING:` imports.

    A package that exports names lazily (nerf4d, distill, graph, render: so that smaga.config imports them
    without torch) imports them for type checkers under TYPE_CHECKING and at run time on first access.
    """
    path = module_file(package)
    if path is None or path.name != "__init__.py":
        return {}
    homes = {}
    for node in ast.parse(path.read_text()).body:
        if not (isinstance(node, ast.If) and _is_type_checking(node.test)):
            continue
        for imp in node.body:
            if isinstance(imp, ast.ImportFrom) and _absolute(package, imp).split(".")[0] == "smaga":
                base = _absolute(package, imp)
                for a in imp.names:
                    sub = f"{base}.{a.name}"
                    homes[a.asname or a.name] = sub if module_file(sub) is not None else base
    return homes


def _absolute(importer: str, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = importer.split(".") if is_package(importer) else importer.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


@functools.cache
def edges(importer: str, type_checking: bool = False) -> tuple[Edge, ...]:
    """The smaga modules one module imports, in source order, each with its line.

    type_checking: also the imports under `if TYPE_CHECKING:` (they never run, but they name what they use).
    """
    path = module_file(importer)
    assert path is not None, importer
    tree = ast.parse(path.read_text(), str(path))
    found: list[Edge] = []
    strings: list[tuple[str, int]] = []
    runs_verbs = False
    for node in _nodes(tree, type_checking):
        if isinstance(node, ast.Import):
            found += [Edge(importer, a.name, node.lineno, "import")
                      for a in node.names if a.name.split(".")[0] == "smaga"]
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(importer, node)
            if base.split(".")[0] != "smaga":
                continue
            subs = [f"{base}.{a.name}" for a in node.names if module_file(f"{base}.{a.name}") is not None]
            found += [Edge(importer, t, node.lineno, "import") for t in subs]
            names = tuple(a.name for a in node.names if f"{base}.{a.name}" not in subs)
            if names or not subs:  # `from smaga.a import b, name`: names read from smaga.a itself
                found.append(Edge(importer, base, node.lineno, "import", names))
            homes = lazy_homes(base)
            found += [Edge(importer, homes[n], node.lineno, "lazy", (n,)) for n in names if n in homes]
            runs_verbs |= base in REGISTRY_MODULES
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            strings.append((node.value, node.lineno))
    for value, line in strings:
        if MODULE_PATH.fullmatch(value) and module_file(value.split(":")[0]) is not None:
            found.append(Edge(importer, value.split(":")[0], line, "string"))
        elif runs_verbs and value in verb_registry():
            found.append(Edge(importer, verb_registry()[value].split(":")[0], line, "verb"))
    return tuple(sorted(found, key=lambda e: (e.line, e.target)))


def closure(roots: list[str], stop) -> dict[str, list[str]]:
    """Every module that running `roots` executes: module -> the import chain that reaches it from a root.

    `stop(edge)` names the edges not followed (neither the target nor the packages Python runs to reach it).
    A dynamic edge ("string", "verb") is taken when its function runs, not on import: it is followed from the
    roots and from the modules dynamic edges reach (a stage runs its dispatch), not from a module that is only
    imported (ablations.tables imports ablations.stage for its paths, it does not run the row's stages).
    """
    chains: dict[str, list[str]] = {}
    entered: set[str] = set()
    todo = deque((root, [root], True) for root in roots)  # breadth first: the shortest chain to each module
    while todo:
        name, chain, enter = todo.popleft()
        for mod in [*parents(name), name]:
            runs = enter and mod == name and mod not in entered
            if mod in chains and not runs:
                continue
            chains.setdefault(mod, chain if mod == name else [*chain, f"(package of {name})"])
            entered |= {mod} if runs else set()
            for e in edges(mod):
                if stop(e) or (e.kind in ("string", "verb") and not runs):
                    continue
                assert module_file(e.target) is not None, (
                    f"{' -> '.join(chains[mod])}: {e.importer} line {e.line} imports {e.target}, which does not exist")
                todo.append((e.target, [*chains[mod], e.target], e.kind in ("string", "verb")))
    return chains
