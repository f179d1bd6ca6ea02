"""Schema of the `ablations` group (conf/ablations/): the rows, the row to run, and the rows' budget.

A row is a named variant of the full model: the `smad.*` fields it changes and, for the node-count rows (table
C), the paper's node count M, scaled to the budget's node count (smaga.ablations.rows.row_nodes). Which row appears in which
table is fixed by its name (smaga.ablations.tables): A* components, B* velocity window, C* node count, MLP the
autoregressive MLP deformer; A4 is the full model and also stands in as B4, C4 and the GNN of the extrapolation
table (the paper's B4 and C4 are the same configuration, with the same numbers).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, Optional

from omegaconf import MISSING

from smaga.errors import SmagaError


@dataclass
class RowConfig:
    """One ablation row (conf/ablations/rows/<name>.yaml)."""

    about: str = MISSING  # one line shown in the tables, e.g. "+ adaptive spring stiffness k_ij"
    smad: Dict[str, Any] = field(default_factory=dict)  # overrides of the smad group (nested keys allowed)
    paper_nodes: Optional[int] = None  # table C: the paper's M; null keeps the profile's graph.n_nodes


@dataclass
class BudgetConfig:
    """What every row changes before its own overrides: the profile's ablation budget (conf/ablations/budget/).

    Picked by the profile's name, so `profile=tiny` / `profile=paper` get their own (empty: rows at that
    profile's sizes) and the default CPU profile gets rows small enough for `make ablations` on 2 cores.
    """

    smad: Dict[str, Any] = field(default_factory=dict)  # overrides of the smad group for every row
    graph: Dict[str, Any] = field(default_factory=dict)  # overrides of the graph group (n_nodes = the C4 size)


@dataclass
class AblationsConfig:
    """The ablation study of one subject (docs/ablations.md)."""

    rows: Dict[str, RowConfig] = field(default_factory=dict)  # name -> row; dvc.yaml runs one stage per name
    row: str = ""  # the row `smaga ablate` runs (ablations.row=A0); the tables stage reads every row
    budget: BudgetConfig = field(default_factory=BudgetConfig)  # applied to every row, before the row itself
    split: str = "test_pose"  # split of tables A, B, C (the paper's ablation numbers are its test numbers)

    def check(self) -> None:
        """Raise SmagaError naming the key: a row name that cannot become a folder and a DVC stage, a row to run
        that is not a row, a paper node count below one. The rows' smad overrides are validated with the rest
        of each row's config (smaga.ablations.rows.row_config)."""
        for name, row in self.rows.items():
            # the name becomes a folder, a DVC stage (ablate@<name>) and a Hydra override value
            if not name.replace("_", "").isalnum():
                raise SmagaError(f"ablations.rows.{name}: a row name may hold only letters, digits and '_'")
            if row.paper_nodes is not None and row.paper_nodes < 1:
                raise SmagaError(f"ablations.rows.{name}.paper_nodes: {row.paper_nodes} must be >= 1")
        if self.row and self.row not in self.rows:
            known = ", ".join(self.rows) or "none"
            raise SmagaError(f"ablations.row: '{self.row}' is not a row of ablations.rows (known: {known})")
        if not self.split:
            raise SmagaError("ablations.split: empty; name the split of tables A, B and C, e.g. test_pose")
