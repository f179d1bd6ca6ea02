"""A row's full config: base config <- the profile's ablation budget <- the row's overrides, schema-validated.

    row_config(cfg, "A0")   the SmagaConfig that `smaga ablate ablations.row=A0` trains and evaluates
    row_nodes(40000, 500)   the paper's node count M scaled to the budget (here 500)

The node-count rows (table C) give the paper's M. The budgeted `graph.n_nodes` (what the full model A4 runs with)
is taken as the image of the paper's full-model M (PAPER_FULL_NODES, row C4), so the documented factor is
n_nodes / 40000: 1000 / 40000 under the default CPU budget, 40000 / 40000 under the paper profile, 150 / 40000
under tiny.
"""

from __future__ import annotations

from typing import Any

from omegaconf import DictConfig, OmegaConf

from smaga.config import SmagaConfig, validate
from smaga.errors import SmagaError

PAPER_FULL_NODES = 40_000  # the paper's M of the full model (rows A4 / B4 / C4)
FULL_ROW = "A4"  # the full model: no overrides; it also stands in as B4, C4 and the GNN deformer


def method_name(row: str) -> str:
    """The `smad.method` of a row: names its model and render folders, so rows never share files."""
    return f"ablate_{row}"


def row_nodes(paper_nodes: int, full_nodes: int) -> int:
    """The paper's M scaled by full_nodes / PAPER_FULL_NODES (at least 2, the graph stage's minimum)."""
    if paper_nodes < 1:
        raise SmagaError(f"paper_nodes: {paper_nodes} must be >= 1")
    return max(2, round(paper_nodes * full_nodes / PAPER_FULL_NODES))


def _plain(cfg: SmagaConfig) -> DictConfig:
    return OmegaConf.create(OmegaConf.to_container(OmegaConf.structured(cfg)))


def budgeted(cfg: SmagaConfig) -> SmagaConfig:
    """The base config with `ablations.budget` applied: what the full model A4 runs with."""
    b = cfg.ablations.budget
    return validate(OmegaConf.merge(_plain(cfg), {"smad": dict(b.smad), "graph": dict(b.graph)}),
                    source="ablations.budget")


def row_overrides(cfg: SmagaConfig, name: str, full_nodes: int | None = None) -> dict[str, Any]:
    """What the row changes relative to the budgeted config: {"smad": {...}, "graph": {"n_nodes": M}}.

    full_nodes: the budgeted graph.n_nodes (computed from cfg when not given).
    """
    for row in cfg.ablations.rows:
        # the name becomes a folder, a DVC stage (ablate@<name>) and a Hydra override value
        if not row.replace("_", "").isalnum():
            raise SmagaError(f"ablations.rows.{row}: a row name may hold only letters, digits and '_'")
    if name not in cfg.ablations.rows:
        known = ", ".join(cfg.ablations.rows) or "none"
        raise SmagaError(f"ablations.row: '{name}' is not a row of ablations.rows (known: {known})")
    row = cfg.ablations.rows[name]
    if "method" in row.smad:
        raise SmagaError(f"ablations.rows.{name}.smad.method: set from the row name ({method_name(name)}); drop it")
    out: dict[str, Any] = {"smad": {**OmegaConf.to_container(OmegaConf.create(dict(row.smad))),
                                    "method": method_name(name)}}
    if row.paper_nodes is not None:
        try:
            full = budgeted(cfg).graph.n_nodes if full_nodes is None else full_nodes
            out["graph"] = {"n_nodes": row_nodes(row.paper_nodes, full)}
        except SmagaError as err:
            raise SmagaError(f"ablations.rows.{name}.{err}") from None
    return out


def row_config(cfg: SmagaConfig, name: str, base: SmagaConfig | None = None) -> SmagaConfig:
    """The budgeted base config with row `name` merged in; SmagaError naming `ablations.rows.<name>` on a bad row.

    A misspelled or mistyped key inside the row, or switches that contradict each other, fail here (validate
    runs every stage config's own checks, SmadConfig.check among them).
    base: budgeted(cfg), when the caller already has it (all_rows builds it once for every row).
    """
    base = budgeted(cfg) if base is None else base
    over = row_overrides(cfg, name, base.graph.n_nodes)
    merged = OmegaConf.merge(_plain(base), over, {"ablations": {"row": name}})
    return validate(merged, source=f"ablations.rows.{name}")


def all_rows(cfg: SmagaConfig) -> dict[str, SmagaConfig]:
    """Every row's config (validates them all: the tables stage and the tests call it)."""
    if FULL_ROW not in cfg.ablations.rows:
        raise SmagaError(f"ablations.rows: no row {FULL_ROW} (the full model every table compares against)")
    base = budgeted(cfg)
    return {name: row_config(cfg, name, base) for name in cfg.ablations.rows}
