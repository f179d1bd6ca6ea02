"""The anny body fitted to a skeleton's rest joints: a template for subjects without a body model of their own.

anny (CC0) is a parametric body whose six phenotype values in [0, 1] set its shape and its joints. Given the
rest joints of a pose file on one of anny's rigs, the phenotype is chosen by bounded least squares on the
joint positions (the translation between the two frames is solved in closed form inside the residual), and
the body of that phenotype, moved by that translation, is the template. The joints fix the skeleton's
proportions, not the girth: what the joints cannot see (weight, muscle) stays near the middle of its range.
"""

from __future__ import annotations

import numpy as np

from smaga.body.anny_body import PHENOTYPE_KEYS, anny_model, anny_rest, load_body
from smaga.errors import SmagaError
from smaga.template.body import BodyTemplate


def check_rig(joint_names: list[str], rig: str) -> list[str]:
    """The bones of anny rig `rig`; SmagaError unless they are exactly `joint_names` (in any order)."""
    bones = list(anny_model(rig).bone_labels)
    if sorted(bones) != sorted(joint_names):
        missing = sorted(set(bones) - set(joint_names))
        raise SmagaError(f"poses.npz: its {len(joint_names)} joints ({', '.join(joint_names[:3])}, ...) are not "
                         f"anny rig {rig!r}'s {len(bones)} bones (missing {', '.join(missing[:3]) or 'none'}); "
                         f"set template.rig to the pose file's rig")
    return bones


def _joints(phenotype: np.ndarray, rig: str, order: np.ndarray) -> np.ndarray:
    pheno = dict(zip(PHENOTYPE_KEYS, map(float, phenotype)))
    return anny_rest(pheno, rig)["rest_bone_heads"].cpu().numpy().astype(np.float64)[order]


def _residual(phenotype: np.ndarray, rig: str, order: np.ndarray, target: np.ndarray) -> np.ndarray:
    joints = _joints(phenotype, rig, order)
    offset = (target - joints).mean(0)  # the least-squares translation for this phenotype
    return (joints + offset - target).ravel()


def fit_anny(joint_names: list[str], rest_joints: np.ndarray, rig: str,
             max_evaluations: int) -> tuple[BodyTemplate, dict]:
    """The anny template of a skeleton and the fit's report.

    Args:
        joint_names: [J] the pose file's joint names (an anny rig's bones, any order).
        rest_joints: [J, 3] the pose file's rest joints (metres, its world frame).
        rig: the anny rig the pose file is on (its bones are the file's joints).
        max_evaluations: body-model evaluations the least-squares fit may spend.
    Returns:
        The template (weights' columns and rest_joints in the pose file's order) and a report: rig, phenotype,
        joint error rms / max (mm) and the worst joint.
    """
    from scipy.optimize import least_squares

    bones = check_rig(joint_names, rig)
    order = np.array([bones.index(n) for n in joint_names])  # pose file joint j -> anny bone order[j]
    target = np.asarray(rest_joints, np.float64)
    x0 = np.full(len(PHENOTYPE_KEYS), 0.5)
    fit = least_squares(_residual, x0, bounds=(0.0, 1.0), args=(rig, order, target), diff_step=1e-3,
                        max_nfev=max_evaluations, x_scale=0.1)
    phenotype = dict(zip(PHENOTYPE_KEYS, map(float, fit.x)))
    body = load_body(phenotype, rig)
    joints = body.rest_joints.astype(np.float64)[order]
    offset = (target - joints).mean(0)
    error = np.linalg.norm(joints + offset - target, axis=1)
    template = BodyTemplate(rest_vertices=body.rest_vertices.astype(np.float64) + offset,
                            faces=body.faces.astype(np.int64), weights=body.weights.astype(np.float64)[:, order],
                            rest_joints=target)
    report = {"source": "anny", "rig": rig, "phenotype": phenotype, "evaluations": int(fit.nfev),
              "joint_error_rms_mm": float(1e3 * np.sqrt((error**2).mean())),
              "joint_error_max_mm": float(1e3 * error.max()), "worst_joint": joint_names[int(error.argmax())],
              "vertices": len(template.rest_vertices), "faces": len(template.faces)}
    return template, report
