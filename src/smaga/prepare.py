"""`smaga prepare`: the pipeline's first stage, one prepared subject from whichever source the subject names.

`subject.kind=synthetic` runs `smaga synth` (the embedded benchmark); `subject.kind=extracted` runs
`smaga extract` on the user's input (kept under data/raw/, which the DVC stage tracks). One stage owns
`data/prepared/<subject>` either way, so the stages after it never care where a subject came from.
"""

from __future__ import annotations

import json
import time
from typing import Any

from smaga.config import SmagaConfig
from smaga.errors import SmagaError
from smaga.io.outputs import write_summary

KINDS = {"synthetic": "smaga.synth.stage", "extracted": "smaga.extract.stage"}


def run(cfg: SmagaConfig) -> None:
    import importlib

    if cfg.subject.kind not in KINDS:
        raise SmagaError(f"subject.kind: '{cfg.subject.kind}' is not one of {sorted(KINDS)}")
    start = time.perf_counter()
    importlib.import_module(KINDS[cfg.subject.kind]).run(cfg)
    meta = json.loads((cfg.paths.prepared(cfg.subject.name) / "meta.json").read_text())
    write_summary(cfg.paths.stage_report("prepare", cfg.subject.name),
                  summary(meta, time.perf_counter() - start))


def summary(meta: dict[str, Any], seconds: float) -> dict[str, Any]:
    """The stage's metrics (reports/stages/prepare/<subject>/summary.json): meta.json's counts and its
    `benchmark` figures (mask height, scored frames per split; synthetic subjects), and the stage's time."""
    doc: dict[str, Any] = {k: v for k, v in meta.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    bench = meta.get("benchmark", {})
    doc.update({k: v for k, v in bench.items() if k != "clips"})
    if "clips" in bench:
        doc["clips"] = {split: len(names) for split, names in bench["clips"].items()}
    doc["seconds"] = round(seconds, 1)
    return doc
