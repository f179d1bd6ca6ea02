"""Where every stage reads and writes. All outputs hang under `paths.root` (default: the repo root)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass
class PathsConfig:
    """Output locations; `paths.root=DIR` relocates data/, models/ and reports/ together."""

    root: str = "."  # every output of every stage lives under this folder

    @property
    def base(self) -> Path:
        return Path(self.root)

    def prepared(self, subject: str) -> Path:
        """The prepared-subject folder (docs/prepared_subject.md) that `synth` and `extract` write."""
        return self.base / "data" / "prepared" / subject

    def canonical(self, subject: str) -> Path:
        """Canonical Gaussians (.ply) of a subject: PGI output and the template initialisation."""
        return self.base / "data" / "canonical" / subject

    def template(self, subject: str) -> Path:
        """The body template of a subject (`smaga template`): template.npz and fit.json."""
        return self.base / "data" / "template" / subject

    def models(self, stage: str, subject: str) -> Path:
        """Checkpoints of a training stage (cached by DVC, not in git)."""
        return self.base / "models" / stage / subject

    def stage_report(self, stage: str, subject: str) -> Path:
        """A stage's own figures, committed to git and declared in dvc.yaml: `summary.json` (its metrics: counts,
        timings, final losses) and, for a training stage, `dvclive/` (DVCLive's metrics.json and plots/metrics/,
        the training curves). `stage` is the stage's output name: prepare, template, nerf4d, graph, or the
        method (smad, smad_c0, lbs)."""
        return self.base / "reports" / "stages" / stage / subject

    def renders(self, method: str, subject: str) -> Path:
        """Renders and deformed positions of a method, read by `evaluate`."""
        return self.base / "data" / "renders" / subject / method

    def reports(self) -> Path:
        return self.base / "reports"
