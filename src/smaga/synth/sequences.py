"""From a subject preset to simulated sequences: mocap clip -> posed anny body -> simulated garment."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

import torch
from scipy.spatial import cKDTree

from smaga.body import (BodyModel, Motion, load_motion, mirror, pose_body, remove_drift, resample, skin, time_scale,
                        with_rest_prefix)
from smaga.synth.cloth import SecondaryMotion, secondary_motion_stat, simulate
from smaga.synth.config import SubjectConfig, SynthConfig
from smaga.synth.garment import Garment


@dataclass
class ClipPlan:
    split: str  # train | test_pose | ood (test_view reuses the train sequences)
    spec: str  # DeepMimic clip name or .bvh path
    speed: float  # time scale (>1 = faster)
    mirrored: bool = False  # mirrored through the body's sagittal plane (a training augmentation)

    @property
    def name(self) -> str:
        stem = self.spec.rsplit("/", 1)[-1].removesuffix(".bvh")
        return (f"{self.split}_{stem}" + ("" if self.speed == 1.0 else f"_x{self.speed:g}")
                + ("_mirror" if self.mirrored else ""))


@dataclass
class SimSequence:
    plan: ClipPlan
    motion: Motion  # on the body's rig, uniform at the preset fps, rest prefix included
    body_vertices: np.ndarray  # [T, V, 3] float32
    body_joints: np.ndarray  # [T, J, 3] float32
    garment_vertices: np.ndarray  # [T, Vg, 3] float32
    secondary: SecondaryMotion  # of the hem over the clip part (after the rest prefix), in the pelvis frame
    unskinned_speed: float  # m/s: hem motion that skinning to the nearest body vertices does not explain


def plan_clips(subject: SubjectConfig, synth: SynthConfig) -> list[ClipPlan]:
    """Every sequence of the benchmark: each training clip, its retimed copies (`synth.augment_speeds`) and its
    mirrored copy (`synth.augment_mirror`); then test_pose and ood, never augmented."""
    m = subject.motion
    train = [ClipPlan("train", c, 1.0) for c in m.train]
    train += [ClipPlan("train", c, s) for c in m.train for s in synth.augment_speeds]
    train += [ClipPlan("train", c, 1.0, mirrored=True) for c in m.train if synth.augment_mirror]
    return (
        train
        + [ClipPlan("test_pose", c, 1.0) for c in m.test_pose]
        + [ClipPlan("ood", c, m.ood_speed) for c in m.ood]
    )


def build_motion(plan: ClipPlan, body: BodyModel, synth: SynthConfig) -> Motion:
    """Retarget, mirror, retime, resample to the preset fps, cut, remove the root drift, prefix the rest pose."""
    motion = load_motion(plan.spec, body)
    if plan.mirrored:
        motion = mirror(motion)
    if plan.speed != 1.0:
        motion = time_scale(motion, plan.speed)
    motion = resample(motion, synth.fps).cut(synth.max_frames_per_clip)
    if synth.remove_drift:
        motion = remove_drift(motion)
    return with_rest_prefix(motion, synth.settle_frames, synth.blend_frames)


def unskinned_speed(garment: Garment, cloth: np.ndarray, body: BodyModel, transforms: np.ndarray,
                    fps: float, start: int) -> float:
    """Mean speed (m/s) of the hem relative to where linear blend skinning would carry it.

    Each hem vertex gets the skinning weights of its nearest rest body vertex (what an LBS avatar does);
    the difference between the simulated hem and that skinned hem, differentiated in time, is the secondary
    motion: ~0 for clothing that follows the body, large for a skirt that swings on.
    Args:
        cloth: [T, Vg, 3] simulated garment; transforms: [T, J, 4, 4] posed bone transforms.
    """
    assert cloth.ndim == 3 and transforms.shape[0] == cloth.shape[0], f"{cloth.shape} vs {transforms.shape}"
    hem_rest = cloth[0, garment.hem].astype(np.float64)
    _, nearest = cKDTree(body.rest_vertices).query(hem_rest)
    weights = torch.from_numpy(body.weights[nearest].astype(np.float64))
    skinned = skin(torch.from_numpy(hem_rest), weights, torch.from_numpy(transforms[start:].astype(np.float64)))
    residual = cloth[start:, garment.hem].astype(np.float64) - skinned.numpy()
    return float(np.linalg.norm(np.diff(residual, axis=0), axis=-1).mean() * fps)


def simulate_sequence(plan: ClipPlan, body: BodyModel, garment: Garment, subject: SubjectConfig,
                      synth: SynthConfig) -> SimSequence:
    motion = build_motion(plan, body, synth)
    posed = pose_body(body, motion)
    cloth = simulate(garment, posed.vertices, posed.joints, body.joint_names, synth.fps, synth.substeps,
                     subject.garment)
    start = synth.settle_frames + synth.blend_frames
    stat = secondary_motion_stat(cloth, posed.joints, body.joint_names, synth.fps, garment.hem, start=start)
    free = unskinned_speed(garment, cloth, body, posed.transforms, synth.fps, start)
    return SimSequence(plan, motion, posed.vertices, posed.joints, cloth, stat, free)


def summary(seq: SimSequence) -> dict:
    return {"name": seq.plan.name, "clip": seq.plan.spec, "split": seq.plan.split, "speed": seq.plan.speed,
            "mirrored": seq.plan.mirrored,
            "frames": int(seq.motion.num_frames), "secondary_motion": asdict(seq.secondary),
            "unskinned_hem_speed": seq.unskinned_speed}
