"""`smaga prepare`: the pipeline's first stage, one prepared subject from whichever source the subject names.

`subject.kind=synthetic` runs `smaga synth` (the embedded benchmark); `subject.kind=extracted` runs
`smaga extract` on the user's input (kept under data/raw/, which the DVC stage tracks). One stage owns
`data/prepared/<subject>` either way, so the stages after it never care where a subject came from.
"""

from __future__ import annotations

from smaga.config import SmagaConfig
from smaga.errors import SmagaError

KINDS = {"synthetic": "smaga.synth.stage", "extracted": "smaga.extract.stage"}


def run(cfg: SmagaConfig) -> None:
    import importlib

    if cfg.subject.kind not in KINDS:
        raise SmagaError(f"subject.kind: '{cfg.subject.kind}' is not one of {sorted(KINDS)}")
    importlib.import_module(KINDS[cfg.subject.kind]).run(cfg)
