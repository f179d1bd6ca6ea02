"""Schema of the `presets` group (conf/presets/): the subjects the preset pipeline runs besides `subject`.

Each entry is a whole subject config, composed by Hydra from conf/subject/<name>.yaml through the group's
defaults list, so params.yaml carries every preset's settings and `dvc exp run -S presets.subjects.dress.
garment.flare=2.5` reruns the dress alone. A stage runs on a preset with `smaga <verb> --params params.yaml
--preset NAME`: the preset's entry replaces `subject` before anything else reads the config.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict

from smaga.synth.config import SubjectConfig


@dataclass
class PresetsConfig:
    """The subjects of `make presets` (docs/presets.md)."""

    subjects: Dict[str, SubjectConfig] = field(default_factory=dict)  # preset name -> its subject config
