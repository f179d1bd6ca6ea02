"""`smaga template`: the body template of a prepared subject, from its pose file alone (no ground truth).

Reads  <root>/data/prepared/<subject>/poses.npz   (joint names and rest joints), meta.json (SMPL's shape)
Writes <root>/data/template/<subject>/template.npz (smaga.template.body) and fit.json (the fit's report)
       <root>/reports/stages/template/<subject>/summary.json (the fit's figures and the stage's time)
"""

from __future__ import annotations

import json
import time

from smaga.config import SmagaConfig
from smaga.io.atomic import atomic_dir
from smaga.io.outputs import write_summary
from smaga.io.subject import PreparedSubject
from smaga.template.anny_fit import fit_anny
from smaga.template.body import save_template, template_file
from smaga.template.config import TemplateConfig
from smaga.template.smpl_body import smpl_template


def source_of(cfg: TemplateConfig, joint_names: list[str]) -> str:
    """The body model a template comes from: the configured one, or for `auto` SMPL's for SMPL's 24 joints."""
    if cfg.source != "auto":
        return cfg.source
    from smaga.extract import SMPL_JOINTS

    return "smpl" if list(joint_names) == SMPL_JOINTS else "anny"


def run(cfg: SmagaConfig) -> None:
    start = time.perf_counter()
    c = cfg.template
    c.check()
    subject = PreparedSubject(cfg.paths.prepared(cfg.subject.name))
    poses = subject.poses()
    if source_of(c, list(poses.joint_names)) == "smpl":
        template, report = smpl_template(subject, poses, c.smpl_model)
    else:
        template, report = fit_anny(list(poses.joint_names), poses.rest_joints, c.rig, c.max_evaluations)
    with atomic_dir(cfg.paths.template(cfg.subject.name)) as tmp:
        save_template(template_file(tmp), template)
        (tmp / "fit.json").write_text(json.dumps(report, indent=1))
    numeric = {k: v for k, v in report.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    write_summary(cfg.paths.stage_report("template", cfg.subject.name),
                  {**numeric, "seconds": round(time.perf_counter() - start, 1)})
    print(f"smaga template: {report['source']}, joint error rms "
          f"{report['joint_error_rms_mm']:.2f} mm, max {report['joint_error_max_mm']:.2f} mm")
