"""`smaga animate`: drive trained avatars with any motion (docs/animate.md).

Not a DVC stage: it reads what the pipeline trained and writes under <root>/animations/, so a new motion costs
no upstream rerun. The public API: `load_motion` (a motion spec on a subject's skeleton), `load_method` (a trained
method as a stream of `Splats` per frame) and `TrajectoryWriter`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.animate.methods import Splats, load_method
    from smaga.animate.motion import DriveMotion, load_motion
    from smaga.animate.outputs import TrajectoryWriter

__all__, __getattr__ = lazy_exports(__name__, {
    "methods": ("Splats", "load_method"),
    "motion": ("DriveMotion", "load_motion"),
    "outputs": ("TrajectoryWriter",),
})
