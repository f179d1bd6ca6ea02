"""The skinned anny body and real motion capture retargeted onto it (see docs/body.md).

Typical use:
    body = load_body({"gender": 0.5, ...})
    motion = resample(retarget(load_deepmimic("spin"), body), fps=30)
    motion = with_rest_prefix(motion.cut(60), settle_frames=15, blend_frames=10)
    posed = pose_body(body, motion)  # vertices [T, V, 3], joints [T, J, 3], transforms [T, J, 4, 4]
"""

from __future__ import annotations

from smaga.body.anny_body import PHENOTYPE_KEYS, BodyModel, load_body
from smaga.body.mocap import SkeletonClip, list_deepmimic_clips, load_bvh, load_deepmimic
from smaga.body.motion import Motion, mirror, remove_drift, resample, time_scale, with_rest_prefix
from smaga.body.posing import PosedBody, pose_body
from smaga.body.retargeting import load_motion, retarget
from smaga.body.skeleton import forward_kinematics, skin

__all__ = [
    "PHENOTYPE_KEYS",
    "BodyModel",
    "Motion",
    "PosedBody",
    "SkeletonClip",
    "forward_kinematics",
    "list_deepmimic_clips",
    "load_body",
    "load_bvh",
    "load_deepmimic",
    "load_motion",
    "mirror",
    "pose_body",
    "remove_drift",
    "resample",
    "retarget",
    "skin",
    "time_scale",
    "with_rest_prefix",
]
