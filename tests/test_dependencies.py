"""pyproject.toml declares exactly the third-party distributions src/smaga imports.

Every `import` / `from ... import` of src/smaga is read with ast (function bodies and `if TYPE_CHECKING:`
included: an import that runs only on first use still needs its distribution). Each third-party top-level
module maps to its distribution through importlib.metadata.packages_distributions(); one not installed here
(an optional extra such as lpips) is taken to be the distribution of its own name.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "smaga"
FIRST_PARTY = {"smaga"}
# extras that hold tools for the tests, never imported by src/smaga
TOOL_EXTRAS = {"dev"}
# runtime dependencies used without an import, so no import can stand for them
NOT_IMPORTED = {
    "dvc",  # the pipeline runner, a CLI (`dvc repro`); src imports dvclive only
    "ninja",  # the build tool torch.utils.cpp_extension.load runs to compile the C++ rasterizer
    "hydra-submitit-launcher",  # a Hydra plugin, found by Hydra itself for `hydra/launcher=ablation_slurm`
}


def normalize(name: str) -> str:
    """PEP 503 name: Pillow, pillow and PIL_low compare equal as pillow / pil-low."""
    return re.sub(r"[-_.]+", "-", name).lower()


def top_level_imports(source: str) -> set[str]:
    """The absolute top-level modules a module's source imports, anywhere in it."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
    return found


def third_party_imports(root: Path) -> dict[str, set[str]]:
    """top-level module -> the files under `root` that import it (stdlib and smaga left out)."""
    modules: dict[str, set[str]] = {}
    for path in sorted(root.rglob("*.py")):
        for mod in top_level_imports(path.read_text()):
            if mod not in sys.stdlib_module_names and mod not in FIRST_PARTY:
                modules.setdefault(mod, set()).add(str(path.relative_to(root.parent.parent)))
    return modules


def distributions(modules: set[str], mapping: dict[str, list[str]]) -> dict[str, set[str]]:
    """top-level module -> normalized names of the distributions that provide it."""
    return {m: {normalize(d) for d in mapping.get(m, [m])} for m in modules}


def requirement_name(requirement: str) -> str:
    match = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", requirement)
    assert match, f"pyproject.toml: unreadable requirement {requirement!r}"
    return normalize(match.group(1))


def declared(pyproject: dict) -> tuple[set[str], set[str]]:
    """(runtime: [project] dependencies and every extra but the tool extras, tools: the tool extras)."""
    project = pyproject["project"]
    runtime = {requirement_name(r) for r in project.get("dependencies", [])}
    tools = set()
    for extra, reqs in project.get("optional-dependencies", {}).items():
        (tools if extra in TOOL_EXTRAS else runtime).update(requirement_name(r) for r in reqs)
    return runtime, tools


def undeclared(provided_by: dict[str, set[str]], runtime: set[str]) -> list[str]:
    """Imported modules no runtime or extra requirement provides."""
    return sorted(m for m, dists in provided_by.items() if not dists & runtime)


def unused(runtime: set[str], provided_by: dict[str, set[str]]) -> list[str]:
    """Declared runtime distributions that no import of src needs (the NOT_IMPORTED tools aside)."""
    imported = set().union(*provided_by.values()) if provided_by else set()
    return sorted(runtime - imported - {normalize(n) for n in NOT_IMPORTED})


def _project() -> tuple[dict[str, set[str]], dict[str, set[str]], set[str]]:
    imports = third_party_imports(SRC)
    provided_by = distributions(set(imports), packages_distributions())
    runtime, _ = declared(tomllib.loads((ROOT / "pyproject.toml").read_text()))
    return imports, provided_by, runtime


def test_every_third_party_import_is_declared():
    imports, provided_by, runtime = _project()
    missing = undeclared(provided_by, runtime)
    assert not missing, "imported but not declared in pyproject.toml: " + "; ".join(
        f"{m} (distribution {sorted(provided_by[m])}, in {sorted(imports[m])[0]})" for m in missing)


def test_every_declared_runtime_dependency_is_imported():
    _, provided_by, runtime = _project()
    extra = unused(runtime, provided_by)
    assert not extra, f"declared in pyproject.toml but never imported by src/smaga: {extra}"


def test_the_allow_list_names_only_declared_runtime_dependencies():
    _, _, runtime = _project()
    assert {normalize(n) for n in NOT_IMPORTED} <= runtime


def test_the_checker_reads_nested_imports_and_catches_both_mistakes():
    source = "import os\nimport numpy.linalg\ndef f():\n    from PIL import Image\n    from . import x\n"
    assert top_level_imports(source) == {"os", "numpy", "PIL"}
    provided_by = distributions({"numpy", "PIL", "absent_mod"}, {"numpy": ["numpy"], "PIL": ["Pillow"]})
    assert provided_by["PIL"] == {"pillow"} and provided_by["absent_mod"] == {"absent-mod"}
    runtime, tools = declared({"project": {"dependencies": ["numpy>=1", "imageio>=2"],
                                           "optional-dependencies": {"dev": ["pytest>=8"], "x": ["absent_mod"]}}})
    assert runtime == {"numpy", "imageio", "absent-mod"} and tools == {"pytest"}
    assert undeclared(provided_by, runtime) == ["PIL"]
    assert unused(runtime, provided_by) == ["imageio"]
