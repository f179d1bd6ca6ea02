"""A row's full config: the base config with the row's overrides merged in, validated by the schema.

    row_config(cfg, "A0")   the SmagaConfig that `smaga ablate ablations.row=A0` trains and evaluates
    row_nodes(40000, 2000)  the paper's node count M scaled to the profile (here 2000)

The node-count rows (table C) give the paper's M; the profile's own `graph.n_nodes` is taken as the image of the
paper's full-model M (PAPER_FULL_NODES, row C4), so the documented factor is graph.n_nodes / 40000: 0.05 under
the default CPU profile (2000 nodes), 1 under the paper profile, 150 / 40000 under tiny.
"""

from __future__ import annotations

from typing import Any

from omegaconf import OmegaConf

from smaga.config import SmagaConfig, validate
from smaga.errors import SmagaError

PAPER_FULL_NODES = 40_000  # the paper's M of the full model (rows A4 / B4 / C4)
FULL_ROW = "A4"  # the full model: no overrides; it also stands in as B4, C4 and the GNN deformer


def method_name(row: str) -> str:
    """The `smad.method` of a row: names its model and render folders, so rows never share files."""
    return f"ablate_{row}"


def row_nodes(paper_nodes: int, base_nodes: int) -> int:
    """The paper's M scaled by base_nodes / PAPER_FULL_NODES (at least 2, the graph stage's minimum)."""
    if paper_nodes < 1:
        raise SmagaError(f"paper_nodes: {paper_nodes} must be >= 1")
    return max(2, round(paper_nodes * base_nodes / PAPER_FULL_NODES))


def _check_names(cfg: SmagaConfig) -> None:
    for name in cfg.ablations.rows:
        # the name becomes a folder, a DVC stage (ablate@<name>) and a Hydra override value
        if not name.replace("_", "").isalnum():
            raise SmagaError(f"ablations.rows.{name}: a row name may hold only letters, digits and '_'")
    if not 0 < cfg.ablations.train_fraction <= 1:
        raise SmagaError(f"ablations.train_fraction: {cfg.ablations.train_fraction} must be in (0, 1]")


def row_overrides(cfg: SmagaConfig, name: str) -> dict[str, Any]:
    """What the row changes relative to `cfg`: {"smad": {...}, "graph": {"n_nodes": M}} (nested dotted keys)."""
    _check_names(cfg)
    if name not in cfg.ablations.rows:
        known = ", ".join(cfg.ablations.rows) or "none"
        raise SmagaError(f"ablations.row: '{name}' is not a row of ablations.rows (known: {known})")
    row = cfg.ablations.rows[name]
    if "method" in row.smad:
        raise SmagaError(f"ablations.rows.{name}.smad.method: set from the row name ({method_name(name)}); drop it")
    smad = OmegaConf.to_container(OmegaConf.create(dict(row.smad)))
    assert isinstance(smad, dict)
    out: dict[str, Any] = {"smad": {**smad, "method": method_name(name)}}
    if row.paper_nodes is not None:
        out["graph"] = {"n_nodes": row_nodes(row.paper_nodes, cfg.graph.n_nodes)}
    return out


def row_config(cfg: SmagaConfig, name: str) -> SmagaConfig:
    """The base config with row `name` merged in and the row training budget applied; SmagaError on a bad row.

    A misspelled or mistyped key inside the row fails here, naming `ablations.rows.<name>` and the key.
    """
    from smaga.smad.simulator import check_config

    over = row_overrides(cfg, name)
    base = OmegaConf.create(OmegaConf.to_container(OmegaConf.structured(cfg)))
    merged = OmegaConf.merge(base, OmegaConf.create(over), {"ablations": {"row": name}})
    # the budget scales the row's own iteration count, so a row that sets smad.train.iterations is scaled too
    train = merged.smad.train
    iterations = max(1, round(cfg.ablations.train_fraction * int(train.iterations)))
    train.iterations = iterations
    train.checkpoint_every = min(int(train.checkpoint_every), iterations)
    train.log_every = min(int(train.log_every), iterations)
    out = validate(merged, source=f"ablations.rows.{name}")
    try:
        check_config(out.smad)
    except SmagaError as err:
        raise SmagaError(f"ablations.rows.{name}: {err}") from None
    return out


def all_rows(cfg: SmagaConfig) -> dict[str, SmagaConfig]:
    """Every row's config (validates them all: the tables stage and the tests call it)."""
    if FULL_ROW not in cfg.ablations.rows:
        raise SmagaError(f"ablations.rows: no row {FULL_ROW} (the full model every table compares against)")
    return {name: row_config(cfg, name) for name in cfg.ablations.rows}
