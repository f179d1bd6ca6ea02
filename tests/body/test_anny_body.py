import numpy as np
import pytest
import torch

from smaga.body import load_body, pose_body
from smaga.body.anny_body import anny_model, anny_rest
from smaga.body.motion import Motion
from smaga.body.rotations import axis_angle_to_matrix
from smaga.errors import SmagaError

CMU_MB = (
    "Hips LHipJoint LeftUpLeg LeftLeg LeftFoot LeftToeBase LowerBack Spine Spine1 LeftShoulder LeftArm LeftForeArm "
    "LeftHand LThumb LeftFingerBase LeftHandFinger1 Neck Neck1 Head RightShoulder RightArm RightForeArm RightHand "
    "RThumb RightFingerBase RightHandFinger1 RHipJoint RightUpLeg RightLeg RightFoot RightToeBase"
).split()


def test_body_is_in_smaga_frame(body):
    assert body.joint_names == CMU_MB
    for arr in (body.rest_vertices, body.rest_joints, body.weights):
        assert arr.dtype == np.float32
    assert body.faces.shape[1] == 3 and body.faces.min() == 0 and body.faces.max() == len(body.rest_vertices) - 1
    assert body.rest_vertices[:, 2].min() == pytest.approx(0.0, abs=1e-6)  # feet on the ground
    np.testing.assert_allclose(body.rest_joints[0, :2], 0.0, atol=1e-6)  # pelvis over the origin
    assert 1.5 < body.height < 1.8
    np.testing.assert_allclose(body.weights.sum(1), 1.0, atol=1e-5)
    toe, ankle = body.joint("LeftToeBase"), body.joint("LeftFoot")
    assert body.rest_joints[toe, 1] < body.rest_joints[ankle, 1] - 0.05  # toes point to -Y: faces -Y
    assert body.rest_joints[body.joint("LeftUpLeg"), 0] > 0.05  # left side at +x (right-handed, z up)


def test_phenotype_changes_the_body_and_is_validated():
    tall, short = load_body({"height": 0.9}), load_body({"height": 0.1})
    assert tall.height > short.height + 0.1
    with pytest.raises(SmagaError, match="unknown keys \\['hieght'\\]"):
        load_body({"hieght": 0.5})
    with pytest.raises(SmagaError, match="\\[0, 1\\]"):
        load_body({"age": 1.5})
    with pytest.raises(SmagaError, match="unknown joint 'Tail'"):
        tall.joint("Tail")


def test_skinning_reproduces_anny(body):
    """Oracle: anny's own forward (local-ref parameterisation, warp skinning) on random poses."""
    model = anny_model("cmu_mb")
    rest = anny_rest(body.phenotype)
    offset = body.rest_vertices[0].astype(np.float64) - rest["rest_vertices"][0].numpy()
    g = torch.Generator().manual_seed(0)
    T, J = 3, len(body.joint_names)
    aa = (torch.rand(T, J, 3, generator=g, dtype=torch.float64) - 0.5) * 1.5
    transl = torch.rand(T, 3, generator=g, dtype=torch.float64) - 0.5
    # anny's local-ref deltas: world-axis rotations about each bone head; the root delta is its world pose.
    P = torch.eye(4, dtype=torch.float64).repeat(T, J, 1, 1)
    P[..., :3, :3] = axis_angle_to_matrix(aa)
    P[:, 0, :3, 3] = rest["rest_bone_heads"][0] + transl
    pheno = {k: torch.tensor([v], dtype=torch.float64) for k, v in body.phenotype.items()}
    with torch.no_grad():
        ref = model(pose_parameters=P, phenotype_kwargs=pheno, pose_parameterization="local-ref")
    motion = Motion(body.joint_names, aa.float().numpy(), transl.float().numpy(), fps=30.0)
    posed = pose_body(body, motion)
    assert posed.vertices.shape == (T, len(body.rest_vertices), 3) and posed.vertices.dtype == np.float32
    err = np.abs(posed.vertices - (ref["vertices"].numpy() + offset)).max()
    assert err < 1e-4, f"max vertex error {err:.2e} m"
    np.testing.assert_allclose(posed.joints, ref["bone_poses"][..., :3, 3].numpy() + offset, atol=1e-4)


def test_pose_body_rejects_another_rig(body):
    motion = Motion(["Hips"], np.zeros((1, 1, 3)), np.zeros((1, 3)), fps=30.0, name="x")
    with pytest.raises(SmagaError, match="motion 'x': joints do not match"):
        pose_body(body, motion)
