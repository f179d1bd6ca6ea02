"""Rows compose from conf/ablations, validate against the schema, and change exactly the intended fields."""

from __future__ import annotations

import dataclasses

import pytest
import yaml
from omegaconf import OmegaConf

from smaga.ablations.rows import FULL_ROW, all_rows, budgeted, method_name, row_config, row_nodes
from smaga.config import compose
from smaga.errors import SmagaError
from tests.helpers import REPO

BASE = compose([])
ROWS = all_rows(BASE)
BUDGETED = budgeted(BASE)
SWITCHES = ("physics_reg", "adaptive_stiffness", "edge_features", "latent_code")


def _smad(cfg) -> dict:
    return OmegaConf.to_container(OmegaConf.structured(cfg.smad))


def _diff(a: dict, b: dict, prefix: str = "") -> set[str]:
    out = set()
    for key in a.keys() | b.keys():
        if isinstance(a.get(key), dict) and isinstance(b.get(key), dict):
            out |= _diff(a[key], b[key], f"{prefix}{key}.")
        elif a.get(key) != b.get(key):
            out.add(prefix + key)
    return out


def _changed(name: str) -> set[str]:
    """Dotted keys in which row `name` differs from the budgeted base config (its method name aside)."""
    base = dataclasses.replace(BUDGETED, ablations=ROWS[name].ablations)
    changed = _diff(OmegaConf.to_container(OmegaConf.structured(base)),
                    OmegaConf.to_container(OmegaConf.structured(ROWS[name])))
    return changed - {"smad.method"}


def test_the_paper_rows_exist_and_every_row_has_its_own_method():
    assert {"A0", "A1", "A2", "A3", "A4", "B0", "B1", "B2", "B3", "C0", "C1", "C2", "C3", "C5", "MLP"} <= set(ROWS)
    assert len({c.smad.method for c in ROWS.values()}) == len(ROWS)
    assert all(c.smad.method == method_name(n) != BASE.smad.method for n, c in ROWS.items())


def test_table_a_adds_one_component_per_row():
    assert _changed(FULL_ROW) == set()
    on = [[getattr(ROWS[f"A{k}"].smad, s) for s in SWITCHES] for k in range(5)]
    assert on == [[k > j for j in range(4)] for k in range(5)]
    # the integrated pin-damper is A1's physics too (smad.pin_damper needs smad.physics_reg)
    assert _changed("A0") == {f"smad.{s}" for s in SWITCHES} | {"smad.pin_damper"}
    assert _changed("A3") == {"smad.latent_code"}


def test_table_b_changes_only_the_velocity_window():
    assert [ROWS[f"B{k}"].smad.tau_v for k in range(4)] + [ROWS[FULL_ROW].smad.tau_v] == [0, 1, 3, 7, 11]
    assert all(_changed(f"B{k}") == {"smad.tau_v"} for k in range(4))


def test_table_c_scales_the_paper_node_count_by_the_profile():
    assert row_nodes(40_000, 2000) == 2000 and row_nodes(5000, 2000) == 250 and row_nodes(100_000, 150) == 375
    nodes = [ROWS[n].graph.n_nodes for n in ("C1", "C2", "C3", FULL_ROW, "C5")]
    full = BASE.ablations.budget.graph["n_nodes"]
    assert nodes == [row_nodes(m, full) for m in (5000, 10_000, 20_000, 40_000, 100_000)] and len(set(nodes)) == 5
    assert all(_changed(n) == {"graph.n_nodes"} for n in ("C1", "C2", "C3", "C5"))
    assert row_config(compose(["profile=tiny"]), "C1").graph.n_nodes == round(5000 * 150 / 40_000)
    assert ROWS["C0"].smad.deformer == "none" and ROWS["MLP"].smad.deformer == "mlp"


@pytest.mark.parametrize("row, preset", [("A0", "a0"), ("B0", "b0"), ("C0", "c0"), ("MLP", "mlp")])
def test_rows_agree_with_the_smad_presets(row, preset):
    """conf/smad/<preset>.yaml is the same variant for `smaga train-smad smad=<preset>`: the two must not drift."""
    want = _smad(budgeted(compose([f"smad={preset}"])))
    assert _diff(want, _smad(ROWS[row])) == {"method"}


def test_the_budget_applies_to_every_row_and_only_to_rows():
    budget = BASE.ablations.budget
    assert budget.smad and budget.graph, "the default CPU profile must shrink the rows"
    for cfg in ROWS.values():
        assert cfg.smad.train.iterations == budget.smad["train"]["iterations"] != BASE.smad.train.iterations
    assert all(c.graph.n_nodes == budget.graph["n_nodes"] for n, c in ROWS.items() if n[0] != "C" or n == "C0")
    tiny, paper = compose(["profile=tiny"]), compose(["profile=paper"])
    assert row_config(tiny, FULL_ROW).smad.train.iterations == tiny.smad.train.iterations
    assert row_config(paper, "C1").graph.n_nodes == 5000  # the paper profile runs the paper's M
    with pytest.raises(SmagaError, match=r"ablations.budget.*n_node"):
        budgeted(compose(["+ablations.budget.graph.n_node=3"]))


def test_bad_rows_fail_naming_the_row_and_key():
    with pytest.raises(SmagaError, match=r"ablations.rows.B1.*tau_vv"):
        row_config(compose(["+ablations.rows.B1.smad.tau_vv=3"]), "B1")
    with pytest.raises(SmagaError, match=r"ablations.rows.B1.*tau_v"):
        row_config(compose(["ablations.rows.B1.smad.tau_v=three"]), "B1")
    with pytest.raises(SmagaError, match=r"ablations.rows.A0.*adaptive_stiffness"):
        row_config(compose(["ablations.rows.A0.smad.adaptive_stiffness=true"]), "A0")
    with pytest.raises(SmagaError, match=r"smad.method"):
        row_config(compose(["+ablations.rows.B1.smad.method=x"]), "B1")
    with pytest.raises(SmagaError, match="'Z9' is not a row"):
        row_config(BASE, "Z9")
    with pytest.raises(SmagaError, match="paper_nodes"):
        row_config(compose(["ablations.rows.C1.paper_nodes=0"]), "C1")


def test_params_yaml_enumerates_the_rows():
    """dvc.yaml's foreach reads the rows from the committed params.yaml; it must hold every composed row."""
    params = yaml.safe_load((REPO / "params.yaml").read_text())
    assert params["ablations"]["rows"] == OmegaConf.to_container(OmegaConf.structured(BASE.ablations))["rows"]
