"""Schema of the `template` stage (conf/template/default.yaml): the body template of subjects of any kind."""

from __future__ import annotations

from dataclasses import dataclass

from smaga.errors import SmagaError

SOURCES = ("auto", "anny", "smpl")  # auto: smpl for SMPL's 24 joints, anny otherwise
RIGS = ("cmu_mb", "mixamo", "game_engine")  # anny's rigs (smaga.body.anny_body builds them)


@dataclass
class TemplateConfig:
    """The naked body mesh and skinning weights the LBS baseline binds to and PGI is compared with.

    Built from the pose file alone (its rest joints), never from ground truth, so a synthetic subject and a
    user's capture get their template the same way.
    """

    source: str = "auto"  # anny: the CC0 anny body, its phenotype fitted to poses.npz's rest joints; smpl: the
    # shaped SMPL body of the model file and betas extract recorded (meta.json "smpl"); auto: by the joints
    smpl_model: str = ""  # SMPL model file; empty = the one extract used (meta.json "smpl")
    rig: str = "cmu_mb"  # the anny rig of the pose file's skeleton (smaga's retargeting and synth use cmu_mb)
    max_evaluations: int = 400  # body-model evaluations the phenotype fit may spend (about 20 ms each)

    def check(self) -> None:
        if self.source not in SOURCES:
            raise SmagaError(f"template.source: '{self.source}' is not one of {list(SOURCES)}")
        if self.rig not in RIGS:
            raise SmagaError(f"template.rig: '{self.rig}' is not one of {list(RIGS)}")
        if self.max_evaluations < 1:
            raise SmagaError(f"template.max_evaluations: {self.max_evaluations} < 1")
