"""Schemas of the `subject` presets and the `synth` stage."""

from __future__ import annotations

from dataclasses import dataclass, field

from omegaconf import MISSING

from smaga.errors import SmagaError


@dataclass
class PhenotypeConfig:
    """anny phenotype values in [0, 1] (anny's own parameter names)."""

    gender: float = 0.5
    age: float = 0.5
    muscle: float = 0.5
    weight: float = 0.5
    height: float = 0.5
    proportions: float = 0.5


@dataclass
class GarmentConfig:
    """A loose garment hung from the waist (or a tight control that follows the body)."""

    kind: str = "skirt"  # skirt | dress | tight
    length: float = 0.45  # metres from the waist line down to the hem
    flare: float = 1.6  # hem radius / waist radius
    stretch_compliance: float = 1e-7  # XPBD compliance of edge constraints (m/N); 0 = inextensible
    bend_compliance: float = 1e-3  # XPBD compliance of bending constraints; larger = softer
    shear_compliance: float = 1e-4  # XPBD compliance of the quad diagonals (in-plane shear); larger = softer
    damping: float = 0.02  # fraction of velocity removed every 1/30 s (air drag), independent of fps/substeps
    mass_per_area: float = 0.2  # kg / m^2
    tether_compliance: float = 0.0  # XPBD compliance binding the bound vertices to the skin; 0 = rigid pin
    clearance: float = 0.012  # metres between the body and the garment as built at rest
    thickness: float = 0.008  # collision margin kept between cloth and body collider (<= clearance)
    preroll: float = 2.0  # seconds simulated (heavily damped) on the first body frame before frame 0


def clip_stem(spec: str) -> str:
    """The clip a spec names, whatever its form: "walk", "mocap/walk.bvh" and "walk.BVH" are one clip."""
    name = spec.replace("\\", "/").rsplit("/", 1)[-1]
    return name[:-4].lower() if name.lower().endswith(".bvh") else name.lower()


@dataclass
class MotionConfig:
    """Which real mocap clips make each split (DeepMimic names, or paths to .bvh files)."""

    train: list[str] = field(default_factory=lambda: ["walk", "run", "jump", "kick", "punch", "dance_a"])
    test_pose: list[str] = field(default_factory=lambda: ["dance_b", "spin"])  # in training in no form
    ood: list[str] = field(default_factory=lambda: ["spinkick"])
    ood_speed: float = 1.0  # time scale of the ood clips (>1 = faster)

    def check(self) -> None:
        """Raise SmagaError naming the key: test_pose and ood must be new motion, the ood speed positive."""
        seen = {clip_stem(c) for c in self.train}
        for key in ("test_pose", "ood"):
            shared = sorted(seen & {clip_stem(c) for c in getattr(self, key)})
            if shared:
                raise SmagaError(f"subject.motion.{key}: {shared} also in subject.motion.train (held-out motion "
                                 "must appear in training in no form)")
        if not self.ood_speed > 0:
            raise SmagaError(f"subject.motion.ood_speed: {self.ood_speed} must be > 0")


@dataclass
class SubjectConfig:
    name: str = MISSING  # folder name under data/prepared/
    kind: str = "synthetic"  # synthetic (built by `smaga synth`) | extracted (built by `smaga extract`)
    phenotype: PhenotypeConfig = field(default_factory=PhenotypeConfig)
    garment: GarmentConfig = field(default_factory=GarmentConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)

    def check(self) -> None:
        self.motion.check()


@dataclass
class SynthConfig:
    """Sizes of the generated benchmark; the profiles scale these."""

    resolution: int = 256  # square image side in pixels
    ssaa: int = 2  # supersampling factor of the mesh rasterizer (anti-aliasing)
    fps: float = 30.0  # frame rate of the prepared video
    max_frames_per_clip: int = 150  # clips are cut to this many frames (their rest prefix not counted)
    # rest-pose frames at the start of every sequence; the garment has settled in its preroll already, so
    # these only give every rollout a still start
    settle_frames: int = 6
    blend_frames: int = 10  # frames to blend from the rest pose into the clip's first pose
    substeps: int = 8  # cloth solver substeps per frame
    n_test_views: int = 3  # held-out cameras at other azimuths
    test_view_stride: int = 8  # every k-th train frame is rendered from the held-out cameras
    margin: float = 0.06  # free image border around the subject, as a fraction of the image side
    # every camera crops to the subject on every frame (per-frame intrinsics in cameras.json, as a monocular
    # pipeline crops each frame to the person): a static rig leaves a crouch or a lean at 0.40 of the frame
    # height where standing fills 0.63 (docs/experiments/benchmark-capture.md); false = a tripod camera
    follow: bool = True
    # training-only augmentation: a copy of every training clip at each of these time scales, and (when
    # augment_mirror) a mirrored copy of every training clip; test_pose and ood are never augmented
    augment_speeds: list[float] = field(default_factory=lambda: [0.8])
    augment_mirror: bool = False
    remove_drift: bool = True  # take each clip's linear root drift out, so the static rig stays framed on the
    # subject (accelerations, and so the garment's dynamics, are unchanged: smaga.body.motion.remove_drift)
    garment_rings: int = 24  # garment mesh rows from waist to hem
    garment_segments: int = 64  # garment mesh columns around the body
    rig: str = "cmu_mb"  # anny rig

    def check(self) -> None:
        bad = [s for s in self.augment_speeds if not s > 0 or s == 1.0]
        if bad:
            raise SmagaError(f"synth.augment_speeds: {bad}: each must be > 0 and not 1 (the clip itself)")
