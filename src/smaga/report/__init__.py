"""`smaga report`: the self-contained HTML comparison of the evaluated methods (docs/evaluation.md).

The public API: `figure_uri` (a matplotlib figure as an inline PNG, for other stages' pages) and the paper's
own numbers shown beside ours (`PAPER_*`, from smaga.report.paper).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.report.media import figure_uri
    from smaga.report.paper import ABLATIONS as PAPER_ABLATIONS
    from smaga.report.paper import MAIN_RESULTS as PAPER_MAIN_RESULTS
    from smaga.report.paper import PSNR_BY_SPLIT as PAPER_PSNR_BY_SPLIT
    from smaga.report.paper import SPIKE_REDUCTION as PAPER_SPIKE_REDUCTION

__all__, __getattr__ = lazy_exports(__name__, {
    "media": ("figure_uri",),
    "paper": ("PAPER_ABLATIONS=ABLATIONS", "PAPER_MAIN_RESULTS=MAIN_RESULTS", "PAPER_PSNR_BY_SPLIT=PSNR_BY_SPLIT",
              "PAPER_SPIKE_REDUCTION=SPIKE_REDUCTION"),
})
