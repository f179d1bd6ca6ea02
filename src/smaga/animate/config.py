"""Schema of `smaga animate` (conf/animate/default.yaml): drive trained avatars with a new motion."""

from __future__ import annotations

from dataclasses import dataclass, field

from smaga.errors import SmagaError

# the short names a user types; any other name is a models/<name>/ folder of a SMAD-family model (an ablation
# row's `smad.method`), or "lbs"
ALIASES = {"smad": "smad", "c0": "smad_c0", "lbs": "lbs"}


@dataclass
class AnimateConfig:
    """What to drive, with what, seen from where, and what to write (docs/animate.md)."""

    # methods side by side, left to right: smad, c0, lbs, or the models/<name>/ folder of a trained SMAD variant
    methods: list[str] = field(default_factory=lambda: ["smad"])
    # a DeepMimic clip name (walk, spin, ...), a .bvh file (CMU joint names) or a pose .npz on the subject's
    # skeleton (rotations [T, J, 3] local axis-angle, transl [T, 3], optional fps and joint_names)
    motion: str = ""
    # a camera of the subject's cameras.json (cam00 is the training camera), or "orbit": the training camera
    # turning once around the subject over the motion
    camera: str = "cam00"
    out: str = ""  # output folder; empty = <root>/animations/<subject>/<motion name>
    speed: float = 1.0  # time scale of a mocap clip (>1 = faster), as the benchmark retimes its ood clips
    max_frames: int = 0  # cut the clip to this many frames before its rest prefix (0 = all of it)
    # the rest pose the rollout starts from and the blend into the clip's first pose (synth.settle_frames and
    # synth.blend_frames): SMAD's state starts at rest, as on every split
    rest_prefix: bool = True
    remove_drift: bool = True  # take the clip's linear root drift out (the benchmark's clips have it removed)
    ply: bool = True  # the deformed Gaussians of every frame as standard 3DGS .ply files
    y_up: bool = False  # write the .ply files y up (most viewers' frame); smaga's world is z up
    video: bool = True  # the mp4 of the methods side by side
    crf: int = 18  # H.264 quality of the mp4 (0 lossless .. 51)
    # synthetic subjects only: simulate the garment under the motion with the benchmark's own simulator,
    # render the truth and score every method on it (evaluate's metrics), metrics.json and index.html
    ground_truth: bool = False
    margin: float = 0.06  # free border per side of a camera that follows the subject (synth.margin)

    def check(self) -> None:
        if not self.methods:
            raise SmagaError("animate.methods: empty; name at least one of smad, c0, lbs")
        if len(set(self.methods)) != len(self.methods):
            raise SmagaError(f"animate.methods: {self.methods} names a method twice")
        for m in self.methods:
            if not m or "/" in m or m.startswith("."):
                raise SmagaError(f"animate.methods: '{m}' is not a method name")
        if self.speed <= 0:
            raise SmagaError(f"animate.speed: {self.speed} must be positive")
        if self.max_frames < 0:
            raise SmagaError(f"animate.max_frames: {self.max_frames} < 0")
        if not 0 <= self.crf <= 51:
            raise SmagaError(f"animate.crf: {self.crf} outside 0..51")
        if not 0.0 <= self.margin < 0.5:
            raise SmagaError(f"animate.margin: {self.margin} outside [0, 0.5)")
        if not (self.video or self.ply or self.ground_truth):
            raise SmagaError("animate: video, ply and ground_truth are all false: nothing to write")

    def model_names(self) -> list[str]:
        """The models/ folder names of `methods` (aliases resolved)."""
        return [ALIASES.get(m, m) for m in self.methods]
