"""Schema of the `report` stage (the methods and their order come from `evaluate.methods`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from smaga.errors import SmagaError


@dataclass
class ReportConfig:
    """What the self-contained `<root>/reports/index.html` shows."""

    subjects: list[str] = field(default_factory=list)  # subjects on the page; empty: only `subject.name`
    compare_split: str = "test_pose"  # split of the side-by-side stills and the animation (its first camera)
    stills: int = 4  # side-by-side frames, evenly spaced over the compare split
    anim_frames: int = 32  # at most this many frames in the animated comparison (evenly subsampled)
    anim_fps: float = 10.0  # playback rate of the animated comparison
    error_gain: float = 4.0  # error panels show |render - gt| times this (clipped to 1)
    frame_height: int = 160  # frames are enlarged by an integer nearest-neighbour factor to about this height
    # splits shown whole as videos (ground truth | each method, every frame, first camera, inline H.264)
    videos: list[str] = field(default_factory=lambda: ["test_pose", "ood"])
    video_crf: int = 23  # H.264 quality of the videos (0 lossless .. 51); 23 keeps a 256^2 split near 1 MB

    def check(self) -> None:
        """Raise SmagaError naming the field when a value is outside its domain (the stage reads every method's
        renders before it would trip over one)."""
        if not self.compare_split:
            raise SmagaError("report.compare_split: empty; name a split, e.g. test_pose")
        for key in ("stills", "anim_frames", "frame_height"):
            if getattr(self, key) < 1:
                raise SmagaError(f"report.{key}: {getattr(self, key)} < 1")
        if not 0 <= self.video_crf <= 51:
            raise SmagaError(f"report.video_crf: {self.video_crf} outside 0..51")
        for key in ("anim_fps", "error_gain"):
            if not getattr(self, key) > 0:
                raise SmagaError(f"report.{key}: {getattr(self, key)} is not > 0")
