"""The motions `smaga animate` takes: pose files on the subject's skeleton, checked before any work."""

from __future__ import annotations

import numpy as np
import pytest

from smaga.animate.config import AnimateConfig
from smaga.animate.motion import load_motion, motion_name
from smaga.errors import SmagaError
from smaga.io.subject import Poses
from smaga.synth.config import SynthConfig

SKELETON = Poses(["root", "a", "b"], np.array([-1, 0, 1]), np.array([[0, 0, 1.0], [0, 0, 1.5], [0, 0, 2.0]]),
                 np.zeros((1, 3, 3), np.float32), np.zeros((1, 3), np.float32))


def _pose_file(path, T=20, J=3, fps=30.0, **extra):
    rot = np.zeros((T, J, 3))
    rot[:, 1, 0] = np.linspace(0, 1, T)
    transl = np.stack([np.linspace(0, 2, T), np.zeros(T), np.zeros(T)], 1)
    np.savez(path, rotations=rot, transl=transl, fps=fps, **extra)
    return str(path)


def _cfg(spec, **kw) -> AnimateConfig:
    return AnimateConfig(motion=spec, **kw)


def test_a_pose_file_gets_the_rest_prefix_and_the_subjects_rate(tmp_path):
    synth = SynthConfig(settle_frames=4, blend_frames=3)
    drive, motion = load_motion(_cfg(_pose_file(tmp_path / "m.npz", fps=60.0)), SKELETON, None, synth, 30.0)
    assert drive.rest_frames == 7 and drive.n_frames == 7 + 10  # 20 frames at 60 fps span 19/60 s: 10 at 30
    np.testing.assert_array_equal(drive.rotations[:4], 0.0)  # the settle frames are the rest pose
    # resampled: the 30 fps frame k is the 60 fps frame 2k, a rotation of 2k/19 (slerp about one axis is linear)
    np.testing.assert_allclose(drive.rotations[7:, 1, 0], 2 * np.arange(10) / 19, atol=1e-6)
    # the linear drift (2 m over the clip) is taken out, as the benchmark does; the first frame keeps its place
    assert abs(drive.transl[-1, 0] - drive.transl[7, 0]) < 1e-5
    assert drive.name == "m" and motion.num_frames == drive.n_frames


def test_without_rest_prefix_or_drift_removal_the_file_plays_as_given(tmp_path):
    cfg = _cfg(_pose_file(tmp_path / "m.npz"), rest_prefix=False, remove_drift=False, max_frames=12)
    drive, _ = load_motion(cfg, SKELETON, None, SynthConfig(), 30.0)
    assert drive.rest_frames == 0 and drive.n_frames == 12
    np.testing.assert_allclose(drive.transl[:, 0], np.linspace(0, 2, 20)[:12], atol=1e-6)


@pytest.mark.parametrize("make, message", [
    (lambda p: _pose_file(p, J=5), r"rotations shape \[20, 5, 3\], the subject's skeleton needs \[T, 3, 3\]"),
    (lambda p: _pose_file(p, joint_names=np.array(["root", "x", "b"])), "joint_names differ"),
    (lambda p: (np.savez(p, rotations=np.zeros((4, 3, 3))), str(p))[1], "needs arrays 'rotations'"),
    (lambda p: _pose_file(p, fps=np.nan), "NaN, inf"),
    (lambda p: (p.write_bytes(b"not a zip"), str(p))[1], "not a pose file"),
    (lambda p: str(p.with_name("absent.npz")), "no such pose file"),
])
def test_a_bad_pose_file_is_one_line_naming_it(tmp_path, make, message):
    spec = make(tmp_path / "bad.npz")
    with pytest.raises(SmagaError, match=message) as err:
        load_motion(_cfg(spec), SKELETON, None, SynthConfig(), 30.0)
    assert "\n" not in str(err.value) and spec.split("/")[-1] in str(err.value)


def test_a_mocap_clip_needs_a_body_and_a_bvh_must_exist(tmp_path):
    with pytest.raises(SmagaError, match="needs retargeting"):
        load_motion(_cfg("spin"), SKELETON, None, SynthConfig(), 30.0)
    with pytest.raises(SmagaError, match="nope.bvh: no such BVH file"):
        load_motion(_cfg(str(tmp_path / "nope.bvh")), SKELETON, None, SynthConfig(), 30.0)
    with pytest.raises(SmagaError, match="animate.motion: empty"):
        load_motion(_cfg(""), SKELETON, None, SynthConfig(), 30.0)


def test_motion_names():
    assert motion_name("/a/b/jump_02.bvh") == "jump_02" and motion_name("spin") == "spin"
    assert motion_name("x/take.npz") == "take"


@pytest.mark.parametrize("kw, message", [
    ({"methods": []}, "empty"), ({"methods": ["smad", "smad"]}, "twice"), ({"methods": ["../x"]}, "not a method"),
    ({"speed": 0.0}, "animate.speed"), ({"crf": 60}, "animate.crf"), ({"margin": 0.5}, "animate.margin"),
    ({"video": False, "ply": False}, "nothing to write"),
])
def test_animate_settings_are_checked(kw, message):
    with pytest.raises(SmagaError, match=message):
        AnimateConfig(**kw).check()


def test_the_cli_short_keys():
    from smaga.cli import animate_aliases

    assert animate_aliases(["motion=spin", "method=lbs", "camera=orbit", "seed=1", "--params", "p.yaml"]) == [
        "animate.motion=spin", "animate.methods=[lbs]", "animate.camera=orbit", "seed=1", "--params", "p.yaml"]
    assert animate_aliases(["rest_prefix=false", "y_up=true", "animate.crf=20"]) == [
        "animate.rest_prefix=false", "animate.y_up=true", "animate.crf=20"]
    assert AnimateConfig(methods=["c0", "smad", "lbs", "a1"]).model_names() == ["smad_c0", "smad", "lbs", "a1"]
