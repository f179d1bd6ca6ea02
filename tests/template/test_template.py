"""`smaga template`: the anny body fitted to a pose file's rest joints, its file, and its errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from smaga.body import Motion, load_body, pose_body
from smaga.config import compose
from smaga.errors import SmagaError
from smaga.io.subject import Poses, SubjectWriter
from smaga.stages import run_stage
from smaga.template import BodyTemplate, fit_anny, read_template, template_file
from smaga.template.body import save_template

PHENOTYPE = {"gender": 0.0, "age": 0.3, "muscle": 0.4, "weight": 0.4, "height": 0.4, "proportions": 0.5}


@pytest.fixture(scope="module")
def body():
    return load_body(PHENOTYPE)


def _poses(body, T: int = 3, seed: int = 0) -> Poses:
    rng = np.random.default_rng(seed)
    J = len(body.joint_names)
    return Poses(list(body.joint_names), body.parents.copy(), body.rest_joints.copy(),
                 (0.3 * rng.standard_normal((T, J, 3))).astype(np.float32),
                 rng.standard_normal((T, 3)).astype(np.float32))


def test_the_fit_recovers_a_known_body_from_shuffled_shifted_joints(body):
    """The joints of a known phenotype, in another order and another frame: the fitted mesh is that body."""
    shift = np.array([0.3, -0.2, 0.1])
    order = np.random.default_rng(1).permutation(len(body.joint_names))
    names = [body.joint_names[j] for j in order]
    template, report = fit_anny(names, body.rest_joints[order] + shift, rig="cmu_mb", max_evaluations=400)
    assert report["rig"] == "cmu_mb" and report["joint_error_max_mm"] < 0.1
    for key, value in PHENOTYPE.items():
        assert report["phenotype"][key] == pytest.approx(value, abs=0.01), key
    assert np.abs(template.rest_vertices - (body.rest_vertices + shift)).max() < 1e-4
    np.testing.assert_allclose(template.weights, body.weights[:, order], atol=1e-6)  # columns follow the file
    np.testing.assert_allclose(template.rest_joints, body.rest_joints[order] + shift, atol=1e-6)


def test_the_posed_template_is_the_posed_body(body):
    """Posed by poses.npz's transforms, the template lands where the body model's own posing puts the body."""
    poses = _poses(body)
    template, _ = fit_anny(list(body.joint_names), body.rest_joints, rig="cmu_mb", max_evaluations=400)
    motion = Motion(list(body.joint_names), poses.rotations, poses.transl, fps=30.0, name="m")
    truth = pose_body(body, motion).vertices
    assert np.abs(template.posed(poses, [0, 2]) - truth[[0, 2]]).max() < 1e-3


def test_a_skeleton_on_no_anny_rig_is_a_one_line_error(body):
    with pytest.raises(SmagaError, match="are not anny rig 'cmu_mb'") as err:
        fit_anny(["root", "spine", "head"], np.zeros((3, 3)), rig="cmu_mb", max_evaluations=10)
    assert "\n" not in str(err.value)


def test_the_stage_writes_the_template_and_its_report_deterministically(body, tmp_path: Path):
    subject = tmp_path / "data" / "prepared" / "s"
    subject.mkdir(parents=True)
    poses = _poses(body)
    SubjectWriter(subject).poses(poses)
    cfg = compose([f"paths.root={tmp_path}", "subject.name=s"])
    out = tmp_path / "data" / "template" / "s"
    run_stage("template", cfg)
    first = (out / "template.npz").read_bytes()
    report = json.loads((out / "fit.json").read_text())
    assert report["source"] == "anny" and report["joint_error_rms_mm"] < 0.1
    t = read_template(template_file(out), len(poses.joint_names))
    assert t.faces.shape[1] == 3 and np.allclose(t.weights.sum(1), 1.0)
    run_stage("template", cfg)
    assert (out / "template.npz").read_bytes() == first
    assert sorted(p.name for p in out.parent.iterdir()) == ["s"]  # no temp folder left beside it


@pytest.mark.parametrize("break_it, message", [
    (lambda t: BodyTemplate(t.rest_vertices * np.nan, t.faces, t.weights, t.rest_joints), "non-finite"),
    (lambda t: BodyTemplate(t.rest_vertices, t.faces, t.weights * 2, t.rest_joints), "sum to 1"),
    (lambda t: BodyTemplate(t.rest_vertices, t.faces + len(t.rest_vertices), t.weights, t.rest_joints), "faces"),
    (lambda t: BodyTemplate(t.rest_vertices, t.faces, t.weights[:, :-1], t.rest_joints[:-1]), "do not fit"),
])
def test_a_bad_template_file_names_itself(break_it, message, tmp_path: Path):
    V, J = 4, 3
    good = BodyTemplate(np.eye(4, 3), np.array([[0, 1, 2], [0, 2, 3]]), np.full((V, J), 1 / J), np.zeros((J, 3)))
    read_template(_saved(tmp_path, good), J)  # the unbroken one reads
    with pytest.raises(SmagaError, match=message) as err:
        read_template(_saved(tmp_path, break_it(good)), J)
    assert str(tmp_path) in str(err.value) and "\n" not in str(err.value)


def test_a_file_that_is_not_a_template_names_itself(tmp_path: Path):
    path = tmp_path / "template.npz"
    path.write_bytes(b"not a zip")
    with pytest.raises(SmagaError, match="template.npz: not a body template"):
        read_template(path, 3)


def _saved(root: Path, t: BodyTemplate) -> Path:
    save_template(template_file(root), t)
    return template_file(root)



def test_the_config_knows_the_rigs_the_body_module_builds():
    from smaga.body.anny_body import RIGS
    from smaga.template.config import RIGS as CONFIG_RIGS

    assert CONFIG_RIGS == RIGS
    with pytest.raises(SmagaError, match="template.rig: 'smpl'"):
        compose(["template.rig=smpl"])
