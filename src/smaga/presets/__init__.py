"""Every synthetic preset through the same stages as the main pipeline (pipelines/presets/dvc.yaml).

The public API: the bars every subject's figures are held to (`PGI_AT_LEAST`, `PGI_AT_MOST`, `PSNR_GAIN_BAR`
on `BAR_SPLIT`). `smaga preset-tables` is the stage.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.presets.tables import BAR_SPLIT, PGI_AT_LEAST, PGI_AT_MOST, PSNR_GAIN_BAR

__all__, __getattr__ = lazy_exports(__name__, {
    "tables": ("BAR_SPLIT", "PGI_AT_LEAST", "PGI_AT_MOST", "PSNR_GAIN_BAR"),
})
