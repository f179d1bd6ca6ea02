import numpy as np
import pytest
import torch

from smaga.body import list_deepmimic_clips, load_bvh, load_deepmimic, load_motion, pose_body, retarget
from smaga.body.mocap import CMU_BVH_UNIT
from smaga.body.skeleton import forward_kinematics
from smaga.errors import SmagaError

CLIPS = ("spin", "walk", "dance_a", "dance_b", "spinkick", "jump")


@pytest.fixture(scope="module")
def retargeted(body):
    """clip name -> (source clip, motion on the body, posed body)."""
    out = {}
    for name in CLIPS:
        clip = load_deepmimic(name)
        motion = retarget(clip, body)
        out[name] = (clip, motion, pose_body(body, motion))
    return out


def _heading(posed, body) -> np.ndarray:
    """[T] unwrapped yaw (radians) of the pelvis's forward direction (rest forward = -Y)."""
    fwd = posed.transforms[:, body.joint("Hips"), :3, :3] @ np.array([0.0, -1.0, 0.0])
    return np.unwrap(np.arctan2(fwd[:, 1], fwd[:, 0]))


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = (a * b).sum(-1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def test_clip_list_has_the_benchmark_clips():
    assert set(CLIPS) <= set(list_deepmimic_clips())


@pytest.mark.parametrize("name", CLIPS)
def test_retargeted_clip_is_sane(retargeted, body, name):
    clip, motion, posed = retargeted[name]
    assert motion.num_frames == len(clip.times) > 30
    assert np.isfinite(posed.vertices).all()
    low = posed.vertices[..., 2].min(1)
    assert low.min() == pytest.approx(0.0, abs=1e-4)  # grounded: touches z = 0, never below
    np.testing.assert_allclose(posed.joints[0, 0, :2], 0.0, atol=1e-5)  # starts over the origin
    assert abs(np.degrees(_heading(posed, body)[0]) + 90) < 1.0  # starts facing -Y
    # Joint angles survive the transfer: knee and elbow flexion equal the source's (directions are rotated
    # copies of the source bones, so lengths differ but angles must not).
    js, _ = forward_kinematics(clip.parents, torch.from_numpy(clip.rest_joints), torch.from_numpy(clip.local_rot),
                               torch.zeros(len(clip.times), 3, dtype=torch.float64))  # fmt: skip
    js, src = js.numpy(), {n: i for i, n in enumerate(clip.joint_names)}
    for s, S, a, b, c in (("left", "Left", "hip", "knee", "ankle"), ("right", "Right", "shoulder", "elbow", "wrist")):
        ja, jb, jc = (js[:, src[f"{s}_{n}"]] for n in (a, b, c))
        src_angle = _angle(jb - ja, jc - jb)
        ta, tb, tc = ((f"{S}UpLeg", f"{S}Leg", f"{S}Foot") if a == "hip" else (f"{S}Arm", f"{S}ForeArm", f"{S}Hand"))
        j = posed.joints
        tgt_angle = _angle(j[:, body.joint(tb)] - j[:, body.joint(ta)], j[:, body.joint(tc)] - j[:, body.joint(tb)])
        np.testing.assert_allclose(tgt_angle, src_angle, atol=0.5)


def test_walk_keeps_feet_on_ground_and_height(retargeted, body):
    _, motion, posed = retargeted["walk"]
    low = posed.vertices[..., 2].min(1)
    assert low.max() < 0.03, f"feet leave the ground by {low.max():.3f} m while walking"
    top = posed.vertices[..., 2].max(1)
    assert np.all(np.abs(top / body.height - 1) < 0.05), f"height range {top.min():.3f}..{top.max():.3f}"
    # walks forward, i.e. towards -Y, by about a metre per cycle
    assert posed.joints[-1, 0, 1] < -0.8 and abs(posed.joints[-1, 0, 0]) < 0.2


def test_walk_knees_bend_forward(retargeted, body):
    _, _, posed = retargeted["walk"]
    fwd = posed.transforms[:, 0, :3, :3] @ np.array([0.0, -1.0, 0.0])
    checked = 0
    for side in ("Left", "Right"):
        hip, knee, ankle = (posed.joints[:, body.joint(f"{side}{n}")] for n in ("UpLeg", "Leg", "Foot"))
        bent = _angle(knee - hip, ankle - knee) > 20
        ahead = ((knee - (hip + ankle) / 2) * fwd).sum(-1)
        assert np.all(ahead[bent] > 0.02), f"{side} knee bends backwards"
        checked += bent.sum()
    assert checked > 10


def test_spin_turns_around(retargeted, body):
    _, _, posed = retargeted["spin"]
    turned = np.degrees(np.abs(np.diff(_heading(posed, body))).sum())
    assert turned > 300


def test_missing_clip_is_named():
    with pytest.raises(SmagaError, match="humanoid3d_moonwalk.txt: no DeepMimic clip 'moonwalk'"):
        load_deepmimic("moonwalk")


_BVH_LEG = """  JOINT {s}HipJoint
  {{
    OFFSET 0 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT {S}UpLeg
    {{
      OFFSET {x} -2 0.5
      CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT {S}Leg
      {{
        OFFSET 0 -7 0
        CHANNELS 3 Zrotation Yrotation Xrotation
        JOINT {S}Foot
        {{
          OFFSET 0 -7 0
          CHANNELS 3 Zrotation Yrotation Xrotation
          End Site
          {{
            OFFSET 0 -0.5 2
          }}
        }}
      }}
    }}
  }}
"""


def _write_bvh(path, legs=("L", "R"), frames=None):
    joints = "".join(_BVH_LEG.format(s=s, S={"L": "Left", "R": "Right"}[s], x=1.5 if s == "L" else -1.5) for s in legs)
    spine = """  JOINT LowerBack
  {
    OFFSET 0 0.5 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
"""
    n_ch = 6 + 3 + 12 * len(legs)
    header = (
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n"
        "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    )
    rows = frames if frames is not None else _frames(n_ch)
    body = f"{header}{joints}{spine}}}\nMOTION\nFrames: {len(rows)}\nFrame Time: 0.05\n"
    path.write_text(body + "\n".join(" ".join(f"{v:g}" for v in r) for r in rows) + "\n")
    return path


def _frames(n_ch):
    rows = np.zeros((3, n_ch))
    rows[:, 1] = 17.0  # hips 17 units up
    rows[1, 6 + 3 + 3 + 2] = 90.0  # frame 1: LeftLeg (the knee) Xrotation +90: the shin swings backwards
    rows[2, 2] = 10.0  # frame 2: hips 10 units forward (+Z, CMU's facing)
    return rows


def test_tiny_bvh_parses_and_retargets(tmp_path, body):
    clip = load_bvh(_write_bvh(tmp_path / "tiny.bvh"))
    assert clip.joint_names[:4] == ["Hips", "LHipJoint", "LeftUpLeg", "LeftLeg"] and clip.fps == pytest.approx(20)
    motion = retarget(clip, body)
    np.testing.assert_array_equal(load_motion(clip.source, body).rotations, motion.rotations)  # .bvh dispatch
    posed = pose_body(body, motion)
    j = posed.joints
    shin = lambda t, S: j[t, body.joint(f"{S}Foot")] - j[t, body.joint(f"{S}Leg")]  # noqa: E731
    # Rest frame: shins take the BVH's straight-down direction; frame 1: left shin points backwards (+Y).
    assert _angle(shin(0, "Left"), np.array([0, 0, -1.0])) < 1.0
    assert _angle(shin(1, "Left"), np.array([0, 1.0, 0])) < 1.0
    assert _angle(shin(1, "Right"), np.array([0, 0, -1.0])) < 1.0
    # Frame 2: the pelvis moves forward (-Y) by 10 units scaled by the leg-length ratio (hip-to-ankle height).
    leg_t = body.rest_joints[body.joint("LeftUpLeg"), 2] - body.rest_joints[body.joint("LeftFoot"), 2]
    step = 10 * CMU_BVH_UNIT * leg_t / (14 * CMU_BVH_UNIT)
    np.testing.assert_allclose(j[2, 0] - j[0, 0], [0, -step, 0], atol=1e-4)


def test_bad_bvh_is_reported(tmp_path, body):
    garbage = tmp_path / "garbage.bvh"
    garbage.write_text("this is not a bvh file\n")
    with pytest.raises(SmagaError, match="garbage.bvh: unreadable BVH"):
        load_bvh(garbage)
    with pytest.raises(SmagaError, match="missing.bvh: unreadable BVH"):
        load_bvh(tmp_path / "missing.bvh")
    one_leg = load_bvh(_write_bvh(tmp_path / "one_leg.bvh", legs=("L",), frames=np.zeros((2, 6 + 3 + 12))))
    with pytest.raises(SmagaError, match=r"one_leg.bvh: BVH lacks joints \['RightUpLeg', 'RightLeg', 'RightFoot'\]"):
        retarget(one_leg, body)
    short = _write_bvh(tmp_path / "short.bvh", frames=np.zeros((2, 5)))
    with pytest.raises(SmagaError, match="short.bvh: frames"):
        load_bvh(short)
