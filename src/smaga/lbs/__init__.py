"""LBS baseline avatar (3DGS-Avatar / GART rigid path): `smaga train-lbs`; see docs/lbs.md.

What it hands on to the pipeline are files (its renders under data/renders/<subject>/lbs/, scored by `smaga
evaluate`). The public API: `TrainedLbs`, the trained avatar posed by any motion (what `smaga animate` drives).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.lbs.inference import TrainedLbs

__all__, __getattr__ = lazy_exports(__name__, {"inference": ("TrainedLbs",)})
