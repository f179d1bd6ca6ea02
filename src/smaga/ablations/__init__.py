"""The paper's ablation tables (A, B, C, GNN vs MLP, extrapolation) as cached rows (docs/ablations.md).

The public API: a row's full config (`row_config`, `all_rows`), its method name, and where it writes
(`workspace`, `row_metrics`). `smaga ablate` and `smaga ablation-tables` are the stages.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smaga._lazy import lazy_exports

if TYPE_CHECKING:
    from smaga.ablations.rows import all_rows, method_name, row_config
    from smaga.ablations.stage import row_metrics, workspace

__all__, __getattr__ = lazy_exports(__name__, {
    "rows": ("all_rows", "method_name", "row_config"),
    "stage": ("row_metrics", "workspace"),
})
