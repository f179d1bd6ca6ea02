"""Public APIs exported on first use, for packages that `smaga.config` imports.

`smaga.config` imports every stage's `<stage>.config`, which runs the stage's `__init__`; were that `__init__` to
import its submodules eagerly, composing a config would import torch and close import cycles with the stage
modules (which import `smaga.config`). So each stage package lists its public names with their home modules
and imports a home on the first access of one of its names (PEP 562 module `__getattr__`). The package also
imports the names under `if TYPE_CHECKING:` for type checkers; tests/test_imports.py checks the two agree.
"""

from __future__ import annotations

import importlib
from typing import Any, Callable


def lazy_exports(package: str, homes: dict[str, tuple[str, ...]]) -> tuple[list[str], Callable[[str], Any]]:
    """`__all__` and the module `__getattr__` of a package whose public names live in its submodules.

    Args:
        package: the package's `__name__`.
        homes: submodule (relative to the package) -> the names it exports; "ALIAS=name" exports `name` as ALIAS.
    """
    where: dict[str, tuple[str, str]] = {}
    for sub, names in homes.items():
        for entry in names:
            alias, _, attr = entry.partition("=")
            where[alias] = (f"{package}.{sub}", attr or alias)
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name: str) -> Any:
        if name not in where:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, attr = where[name]
        value = namespace[name] = getattr(importlib.import_module(module), attr)  # later lookups skip this
        return value

    return sorted(where), __getattr__
