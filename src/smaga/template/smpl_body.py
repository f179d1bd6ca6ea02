"""The SMPL body as a template: the user's model file shaped by the betas extract recorded.

SMPL subjects (ZJU-MoCap, PeopleSnapshot, 4D-Dress, a user's SMPL pose file) carry their fitted shape: extract
writes the model file and the betas into meta.json ("smpl"), and poses.npz's rest joints are that shaped body's
J_regressor joints. The template is the shaped rest mesh with SMPL's faces and LBS weights (no pose blend shapes:
the baseline's skinning is plain LBS, as SMPL's own is without them).
"""

from __future__ import annotations

import numpy as np

from smaga.errors import SmagaError
from smaga.io.subject import PreparedSubject, Poses
from smaga.template.body import BodyTemplate


def smpl_template(subject: PreparedSubject, poses: Poses, model_file: str) -> tuple[BodyTemplate, dict]:
    """The shaped SMPL template of an extracted SMPL subject and its report (joint error against poses.npz)."""
    from smaga.extract import SMPL_JOINTS, shaped_smpl

    if list(poses.joint_names) != SMPL_JOINTS:
        raise SmagaError(f"{subject.root / 'poses.npz'}: template.source=smpl needs SMPL's 24 joints in SMPL's "
                         f"order (got {len(poses.joint_names)}: {', '.join(poses.joint_names[:3])}, ...)")
    shape = subject.meta().get("smpl")
    if not shape:
        raise SmagaError(f"{subject.root / 'meta.json'}: no SMPL shape recorded (\"smpl\": model and betas); "
                         f"extract it from SMPL parameters, or supply a template.npz (docs/lbs.md)")
    model = model_file or shape["model"]
    body = shaped_smpl(model, np.asarray(shape["betas"], np.float64))
    error = np.linalg.norm(body["joints"] - poses.rest_joints, axis=1)
    template = BodyTemplate(body["vertices"], body["faces"], body["weights"], np.asarray(poses.rest_joints, np.float64))
    report = {"source": "smpl", "model": model, "betas": list(shape["betas"]),
              "joint_error_rms_mm": float(1e3 * np.sqrt((error**2).mean())),
              "joint_error_max_mm": float(1e3 * error.max()), "worst_joint": SMPL_JOINTS[int(error.argmax())],
              "vertices": len(template.rest_vertices), "faces": len(template.faces)}
    return template, report
