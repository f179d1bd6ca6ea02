"""The pipeline's stage verbs and the one way to run a stage on a validated config.

The CLI (`smaga <verb>`) and the stages that run other stages (`smaga ablate` runs graph, train-smad and
evaluate on each row) both import this module, so no stage imports the CLI. A verb's module is imported only
when the verb runs: `smaga params` and the config tests never import torch.
"""

from __future__ import annotations

import importlib
import sys
import time
from typing import Callable

from smaga.config import SmagaConfig
from smaga.runtime import configure_torch

# verb -> "module:function" taking a SmagaConfig; each one is a DVC stage's command (dvc.yaml)
STAGES: dict[str, str] = {
    "prepare": "smaga.prepare:run",  # synth or extract, by subject.kind (the first DVC stage)
    "synth": "smaga.synth.stage:run",
    "extract": "smaga.extract.stage:run",
    "evaluate": "smaga.evaluate.stage:run",
    "report": "smaga.report.stage:run",
    "nerf4d": "smaga.nerf4d.stage:run",
    "distill": "smaga.distill.stage:run",
    "template": "smaga.template.stage:run",
    "train-lbs": "smaga.lbs.stage:run",
    "graph": "smaga.graph.stage:run",
    "train-smad": "smaga.smad.stage:run",
    "ablate": "smaga.ablations.stage:run",
    "ablation-tables": "smaga.ablations.tables:run",
    "preset-tables": "smaga.presets.tables:run",
    "animate": "smaga.animate.stage:run",  # not in dvc.yaml: drives trained models with a new motion
}


def resolve(target: str) -> Callable:
    """The function a "module:function" string names (imports the module)."""
    module, func = target.split(":")
    return getattr(importlib.import_module(module), func)


def stage_function(verb: str) -> Callable[[SmagaConfig], None]:
    """The `run(cfg)` of a stage verb, without the run's torch set-up (for a stage that runs another)."""
    return resolve(STAGES[verb])


def run_stage(verb: str, cfg: SmagaConfig) -> None:
    """Run one stage on a validated config: torch's threads and determinism first, the time on stderr after."""
    configure_torch(cfg.threads, cfg.device)
    start = time.perf_counter()
    stage_function(verb)(cfg)
    print(f"smaga {verb}: done in {time.perf_counter() - start:.1f} s", file=sys.stderr)
