"""A motion written as BVH reads back (load_bvh, then retargeting onto the same body) as the same motion."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from smaga.body import load_bvh, load_deepmimic, resample, retarget
from smaga.body.bvh import write_bvh
from smaga.body.rotations import axis_angle_to_matrix
from smaga.errors import SmagaError


def _matrices(aa: np.ndarray) -> np.ndarray:
    return axis_angle_to_matrix(torch.from_numpy(aa.astype(np.float64))).numpy()


def test_a_retargeted_clip_survives_the_bvh_round_trip(body, tmp_path):
    # the whole clip: retargeting grounds a clip on its lowest point over all its frames
    motion = resample(retarget(load_deepmimic("kick"), body), 30.0)
    write_bvh(tmp_path / "kick.bvh", motion, body)
    clip = load_bvh(tmp_path / "kick.bvh")
    assert clip.skeleton == "cmu" and clip.fps == pytest.approx(30.0) and len(clip.local_rot) == motion.num_frames
    assert clip.fps == 30.0 and resample(retarget(clip, body), 30.0).num_frames == motion.num_frames  # no frame lost
    back = retarget(clip, body)
    assert back.joint_names == motion.joint_names
    # the same local rotations (6-decimal degrees in the file) and root path (6-decimal BVH units)
    np.testing.assert_allclose(_matrices(back.rotations), _matrices(motion.rotations), atol=2e-5)
    np.testing.assert_allclose(back.transl, motion.transl, atol=1e-4)


def test_a_bvh_needs_a_uniform_motion_on_the_rig(body, tmp_path):
    motion = resample(retarget(load_deepmimic("kick"), body), 30.0).cut(4)
    uneven = dataclasses.replace(motion, times=motion.times * np.array([1.0, 1.0, 1.2, 1.3]))
    with pytest.raises(SmagaError, match="resample the motion first"):
        write_bvh(tmp_path / "x.bvh", uneven, body)
    with pytest.raises(SmagaError, match="not the rig's"):
        write_bvh(tmp_path / "y.bvh", dataclasses.replace(motion, joint_names=motion.joint_names[::-1]), body)
    assert not list(tmp_path.iterdir())
