"""The SMPL template of an extracted SMPL subject: the user's model file shaped by the recorded betas, posed by
poses.npz equal to SMPL's own forward pass (smplx), Rh / Th included."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from smaga.config import compose
from smaga.errors import SmagaError
from smaga.stages import run_stage
from smaga.template import read_template, template_file
from tests.extract.helpers import extract
from tests.extract.layouts import fake_smpl_model, ring_cameras, write_zju


@pytest.fixture(scope="module")
def zju_subject(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("zju_template")
    n = 4
    gt = write_zju(tmp / "CoreView_377", ring_cameras(23, 16), n, {0: list(range(n)), **{c: [0] for c in range(1, 23)}})
    model = fake_smpl_model(tmp / "SMPL_NEUTRAL.pkl")
    subject = extract(tmp, "zju", "extract.source=zju_mocap", f"extract.input={tmp / 'CoreView_377'}",
                      "extract.crop=false", "extract.resolution=0", f"extract.poses.smpl_model={model}")
    return tmp / "out", subject, gt, model


def test_the_smpl_template_poses_as_smpl_does(zju_subject):
    from smplx import SMPL
    from smplx.lbs import lbs

    root, subject, gt, model = zju_subject
    run_stage("template", compose([f"paths.root={root}", "subject=custom", "subject.name=zju"]))
    poses = subject.poses()
    t = read_template(template_file(root / "data" / "template" / "zju"), 24)
    ours = t.posed(poses, list(range(4)))
    smpl = SMPL(model_path=str(model))
    p = torch.from_numpy(gt["poses"].reshape(4, 72)).float()
    betas = torch.from_numpy(np.asarray(gt["betas"], np.float32))[None].expand(4, -1)
    with torch.no_grad():  # smplx's own LBS (the model's forward adds extra joints a 40-vertex fake lacks)
        out = lbs(betas, p, smpl.v_template, smpl.shapedirs, smpl.posedirs, smpl.J_regressor, smpl.parents,
                  smpl.lbs_weights)[0].double().numpy()
    Rh = Rotation.from_rotvec(gt["Rh"].reshape(-1, 3))
    theirs = np.stack([Rh[k].apply(out[k]) + gt["Th"].reshape(-1, 3)[k] for k in range(4)])  # EasyMocap's x -> Rh x + Th
    assert np.abs(ours - theirs).max() < 1e-4
    import json

    fit = json.loads((root / "data" / "template" / "zju" / "fit.json").read_text())
    assert fit["source"] == "smpl" and fit["joint_error_max_mm"] < 1e-3


def test_smpl_without_a_recorded_shape_is_a_one_line_error(zju_subject, tmp_path: Path):
    import json
    import shutil

    root, subject, _, _ = zju_subject
    dest = tmp_path / "data" / "prepared" / "zju"
    shutil.copytree(subject.root, dest)
    meta = json.loads((dest / "meta.json").read_text())
    meta["smpl"] = None
    (dest / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(SmagaError, match="meta.json: no SMPL shape recorded") as err:
        run_stage("template", compose([f"paths.root={tmp_path}", "subject=custom", "subject.name=zju"]))
    assert "\n" not in str(err.value) and not (tmp_path / "data" / "template").exists()
