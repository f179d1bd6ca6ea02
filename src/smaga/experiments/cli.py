"""`smaga experiment <name> [flags] [overrides]`: run one research probe; `smaga experiment` lists them.

Each probe parses its own flags into its own `Config` (smaga.experiments.<module>.main); the trailing
`key=value` overrides compose the pipeline's config the probe reads (paths.root=DIR subject=skirt_long).
"""

from __future__ import annotations

import ast
import importlib.util
import json
import sys

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.stages import resolve

# name -> "module:main" taking argv (list[str]); a module is imported only when its experiment runs
EXPERIMENTS: dict[str, str] = {
    "pgi": "smaga.experiments.pgi:main",
    "warp": "smaga.experiments.warp:main",
    "distill": "smaga.experiments.frontier:main",
    "headroom": "smaga.experiments.headroom:main",
    "dynamics": "smaga.experiments.dynamics:main",
}


def about(target: str) -> str:
    """The first line of an experiment module's docstring, read without importing it (no torch to list)."""
    spec = importlib.util.find_spec(target.split(":")[0])
    if spec is None or not spec.origin:
        return "(module not found)"
    with open(spec.origin, encoding="utf-8") as f:
        doc = ast.get_docstring(ast.parse(f.read())) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def listing() -> str:
    width = max(map(len, EXPERIMENTS))
    rows = [f"  {name:<{width}}  {about(target)}" for name, target in EXPERIMENTS.items()]
    return ("usage: smaga experiment <name> [flags] [overrides]   (smaga experiment <name> --help: its flags)\n"
            "experiments:\n" + "\n".join(rows))


def pipeline_config(name: str, overrides: list[str], threads: int) -> SmagaConfig:
    """The composed pipeline config of an experiment's overrides, torch's threads set (`threads` checked first)."""
    from smaga.config import compose
    from smaga.runtime import configure_torch

    if threads <= 0:
        raise SmagaError(f"experiment {name}: --threads must be positive")
    cfg = compose(overrides)
    configure_torch(threads, cfg.device)
    return cfg


def print_json(result) -> None:
    json.dump(result, sys.stdout, indent=1)
    sys.stdout.write("\n")


def main(argv: list[str]) -> None:
    if not argv or argv[0] in ("-h", "--help", "list"):
        print(listing())
        return
    name, args = argv[0], argv[1:]
    if name not in EXPERIMENTS:
        raise SmagaError(f"unknown experiment '{name}'; known: {', '.join(EXPERIMENTS)}")
    resolve(EXPERIMENTS[name])(args)
