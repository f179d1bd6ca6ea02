"""The embedded benchmark: a skinned anny body driven by real mocap and a simulated garment, rendered by the
ground-truth mesh rasterizer of `smaga.scene`.

The public API (what `smaga animate` simulates a new motion's truth with, the benchmark's own way):
    motion = build_motion(ClipPlan("animate", "spin", 1.0), body, cfg.synth)  # retarget, retime, rest prefix
    garment = make_garment(body.rest_vertices, body.rest_joints, body.joint_names, cfg.subject.garment, ...)
    cloth = simulate(garment, posed.vertices, posed.joints, body.joint_names, fps, substeps, cfg.subject.garment)
    rgb, mask = render_frame(body, body_uv(body.rest_vertices), garment, body_v, garment_v, cam, ssaa)
    cams = follow_cameras(cams, [body_v, garment_v], margin)  # the camera cropping to the subject per frame
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.synth.cameras import follow_cameras
    from smaga.synth.cloth import simulate
    from smaga.synth.garment import make_garment
    from smaga.synth.sequences import ClipPlan, build_motion
    from smaga.synth.frames import body_uv, render_frame

__all__, __getattr__ = lazy_exports(__name__, {
    "cameras": ("follow_cameras",),
    "cloth": ("simulate",),
    "frames": ("body_uv", "render_frame"),
    "garment": ("make_garment",),
    "sequences": ("ClipPlan", "build_motion"),
})
