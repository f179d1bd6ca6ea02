"""The motion an animation is driven by, on the subject's own skeleton.

Three kinds of `animate.motion`: a DeepMimic clip name or a CMU-named .bvh file, retargeted onto the subject's
body exactly as the benchmark retargets its clips (`smaga.synth.sequences.build_motion`: retime, resample to
the subject's frame rate, cut, remove the root drift, prefix the rest pose), or a pose .npz already on the
subject's skeleton. The body a mocap clip is retargeted onto is the subject's template (`smaga template`:
fitted to the pose file, so a capture has one too); a synthetic subject's truth is simulated on its own body.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from smaga.animate.config import AnimateConfig
from smaga.body import BodyModel, Motion, remove_drift, resample, with_rest_prefix
from smaga.errors import SmagaError
from smaga.io.subject import Poses
from smaga.synth.config import SynthConfig

# a clip is cut to `max_frames`; 0 keeps all of it (the benchmark cuts at synth.max_frames_per_clip)
_UNCUT = 10**9


@dataclass
class DriveMotion:
    """T frames of the subject's skeleton: what every method is driven by."""

    name: str  # the output folder's default name
    source: str  # animate.motion as given
    rotations: np.ndarray  # [T, J, 3] float32 local axis-angle (joint 0 = global orientation)
    transl: np.ndarray  # [T, 3] float32 root translation
    fps: float
    rest_frames: int  # leading frames of the rest prefix: rolled through, left out of every score

    @property
    def n_frames(self) -> int:
        return self.rotations.shape[0]

    def poses(self, skeleton: Poses) -> Poses:
        """The motion as a pose file on `skeleton`'s joints."""
        return Poses(skeleton.joint_names, skeleton.parents, skeleton.rest_joints, self.rotations, self.transl)


def motion_name(spec: str) -> str:
    stem = Path(spec).name
    for suffix in (".bvh", ".npz", ".BVH", ".NPZ"):
        stem = stem.removesuffix(suffix)
    return stem or "motion"


def template_body(template_dir: Path, skeleton: Poses) -> BodyModel:
    """The subject's template as a `BodyModel` on its skeleton: what retargeting scales and grounds a clip on."""
    from smaga.template import read_template, template_file

    fit = template_dir / "fit.json"
    if not fit.is_file():
        raise SmagaError(f"{fit}: missing; the body template is written by `smaga template`")
    try:
        report = json.loads(fit.read_text())
    except json.JSONDecodeError as err:
        raise SmagaError(f"{fit}: invalid JSON ({err})") from None
    if report.get("source") != "anny":
        raise SmagaError(f"{fit}: the template is {report.get('source')!r}; retargeting a mocap clip needs the anny "
                         "rig: give animate.motion as a pose .npz on the subject's skeleton")
    body = read_template(template_file(template_dir), len(skeleton.joint_names))
    return BodyModel(rest_vertices=body.rest_vertices.astype(np.float32), faces=body.faces,
                     joint_names=list(skeleton.joint_names), parents=np.asarray(skeleton.parents, np.int64),
                     rest_joints=body.rest_joints.astype(np.float32), weights=body.weights.astype(np.float32),
                     rig=str(report.get("rig", "cmu_mb")), phenotype=dict(report.get("phenotype", {})))


def _rest(cfg: AnimateConfig, synth: SynthConfig) -> tuple[int, int]:
    return (synth.settle_frames, synth.blend_frames) if cfg.rest_prefix else (0, 0)


def mocap_motion(spec: str, body: BodyModel, cfg: AnimateConfig, synth: SynthConfig, fps: float) -> Motion:
    """A DeepMimic clip or .bvh file on `body`'s rig, prepared as the benchmark prepares its clips."""
    from smaga.synth import ClipPlan, build_motion

    settle, blend = _rest(cfg, synth)
    plan_cfg = dataclasses.replace(synth, fps=fps, max_frames_per_clip=cfg.max_frames or _UNCUT,
                                   remove_drift=cfg.remove_drift, settle_frames=settle, blend_frames=blend)
    return build_motion(ClipPlan("animate", spec, cfg.speed), body, plan_cfg)


def pose_file_motion(path: Path, skeleton: Poses, cfg: AnimateConfig, synth: SynthConfig, fps: float) -> Motion:
    """A pose .npz on the subject's skeleton (its joint count, and its joint names when it has them)."""
    if not path.is_file():
        raise SmagaError(f"{path}: no such pose file")
    try:
        with np.load(path, allow_pickle=False) as z:
            if "rotations" not in z or "transl" not in z:
                raise SmagaError(f"{path}: a pose file needs arrays 'rotations' [T, J, 3] and 'transl' [T, 3], "
                                 f"has {sorted(z.files)}")
            rot, transl = np.asarray(z["rotations"], np.float64), np.asarray(z["transl"], np.float64)
            names = [str(n) for n in z["joint_names"]] if "joint_names" in z else None
            src_fps = float(z["fps"]) if "fps" in z else fps
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        raise SmagaError(f"{path}: not a pose file ({type(err).__name__}: {err})") from None
    J = len(skeleton.joint_names)
    if rot.ndim != 3 or rot.shape[1:] != (J, 3):
        raise SmagaError(f"{path}: rotations shape {list(rot.shape)}, the subject's skeleton needs [T, {J}, 3]")
    if transl.shape != (rot.shape[0], 3):
        raise SmagaError(f"{path}: transl shape {list(transl.shape)}, expected [{rot.shape[0]}, 3]")
    if names is not None and names != list(skeleton.joint_names):
        raise SmagaError(f"{path}: joint_names differ from the subject's poses.npz")
    if not (np.isfinite(rot).all() and np.isfinite(transl).all()) or not np.isfinite(src_fps) or src_fps <= 0:
        raise SmagaError(f"{path}: rotations, transl or fps has NaN, inf or a non-positive rate")
    if rot.shape[0] < 2:
        raise SmagaError(f"{path}: {rot.shape[0]} frame(s); a motion needs at least 2")
    motion = Motion(list(skeleton.joint_names), rot, transl, src_fps, name=motion_name(str(path)))
    motion = resample(motion, fps).cut(cfg.max_frames or _UNCUT)
    if cfg.remove_drift:
        motion = remove_drift(motion)
    return with_rest_prefix(motion, *_rest(cfg, synth))


def load_motion(cfg: AnimateConfig, skeleton: Poses, body: BodyModel | None, synth: SynthConfig,
                fps: float) -> tuple[DriveMotion, Motion]:
    """The motion of `cfg.motion` at `fps` on `skeleton`, and the same as a `Motion` (for the truth simulation).

    `body` retargets a mocap clip (None: only a pose file is accepted)."""
    spec = cfg.motion
    if not spec:
        raise SmagaError("animate.motion: empty; give a DeepMimic clip name, a .bvh file or a pose .npz")
    if spec.lower().endswith(".npz"):
        motion = pose_file_motion(Path(spec), skeleton, cfg, synth, fps)
    else:
        if spec.lower().endswith(".bvh") and not Path(spec).is_file():
            raise SmagaError(f"{spec}: no such BVH file")
        if body is None:
            raise SmagaError(f"animate.motion: {spec} needs retargeting, which needs the subject's body template")
        motion = mocap_motion(spec, body, cfg, synth, fps)
    rest = sum(_rest(cfg, synth))
    if motion.num_frames <= rest:
        raise SmagaError(f"animate.motion: {spec} has no frame after its {rest} rest frames")
    drive = DriveMotion(motion_name(spec), spec, motion.rotations, motion.transl, fps, rest)
    return drive, motion
