"""Schemas of the `subject` presets and the `synth` stage."""

from __future__ import annotations

from dataclasses import dataclass, field

from omegaconf import MISSING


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


@dataclass
class MotionConfig:
    """Which real mocap clips make each split (DeepMimic names, or paths to .bvh files)."""

    train: list[str] = field(default_factory=lambda: ["dance_a", "walk"])
    test_pose: list[str] = field(default_factory=lambda: ["dance_b"])
    ood: list[str] = field(default_factory=lambda: ["spinkick"])
    ood_speed: float = 1.0  # time scale of the ood clips (>1 = faster)


@dataclass
class SubjectConfig:
    name: str = MISSING  # folder name under data/prepared/
    kind: str = "synthetic"  # synthetic (built by `smaga synth`) | extracted (built by `smaga extract`)
    phenotype: PhenotypeConfig = field(default_factory=PhenotypeConfig)
    garment: GarmentConfig = field(default_factory=GarmentConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)


@dataclass
class SynthConfig:
    """Sizes of the generated benchmark; the profiles scale these."""

    resolution: int = 128  # square image side in pixels
    ssaa: int = 3  # supersampling factor of the mesh rasterizer (anti-aliasing)
    fps: float = 30.0  # frame rate of the prepared video
    max_frames_per_clip: int = 60  # clips are cut to this many frames after the rest prefix
    settle_frames: int = 15  # rest-pose frames at the start of every sequence (garment settles)
    blend_frames: int = 10  # frames to blend from the rest pose into the clip's first pose
    substeps: int = 8  # cloth solver substeps per frame
    n_test_views: int = 3  # held-out cameras at other azimuths
    test_view_stride: int = 4  # every k-th train frame is rendered from the held-out cameras
    margin: float = 0.06  # free image border around the subject, as a fraction of the image side
    garment_rings: int = 24  # garment mesh rows from waist to hem
    garment_segments: int = 64  # garment mesh columns around the body
    rig: str = "cmu_mb"  # anny rig
