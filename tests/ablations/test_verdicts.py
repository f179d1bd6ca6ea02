"""The verdict logic on hand-made numbers, holding and failing cases both."""

from __future__ import annotations

import math

from smaga.ablations import verdicts as vd


def test_monotone():
    assert vd.monotone([("A0", 25.0), ("A1", 26.0), ("A2", 26.5)], "c").held
    v = vd.monotone([("A0", 25.0), ("A1", 26.0), ("A2", 25.9), ("A3", 27.0)], "c")
    assert not v.held and "A1 26.00 -> A2 25.90" in v.detail and "1 of 3" in v.detail
    assert not vd.monotone([("A0", 25.0), ("A1", 25.0)], "c").held  # a tie shows no gain
    assert not vd.monotone([("A0", 25.0)], "c").held
    assert not vd.monotone([("A0", 25.0), ("A1", math.nan)], "c").held


def test_worst():
    rows = [("B0", 22.0), ("B1", 24.0), ("B2", 23.0)]
    assert vd.worst(rows, "B0", "c").held
    v = vd.worst([("B0", 23.5), ("B1", 24.0), ("B2", 23.0)], "B0", "c")
    assert not v.held and "B2" in v.detail
    assert not vd.worst([("B0", 23.0), ("B1", 23.0)], "B0", "c").held
    assert not vd.worst(rows, "B9", "c").held


def test_sweet_spot():
    assert vd.sweet_spot([("C1", 25.0), ("C2", 26.0), ("C4", 27.0), ("C5", 26.5)], "c").held
    low = vd.sweet_spot([("C1", 27.0), ("C2", 26.0), ("C5", 25.0)], "c")
    assert not low.held and "smallest" in low.detail
    high = vd.sweet_spot([("C1", 25.0), ("C2", 26.0), ("C5", 27.0)], "c")
    assert not high.held and "largest" in high.detail
    assert not vd.sweet_spot([("C1", 25.0), ("C2", 27.0), ("C3", 27.0), ("C5", 25.0)], "c").held
    assert not vd.sweet_spot([("C1", 25.0), ("C2", 27.0)], "c").held


def test_better_and_descending():
    assert vd.better(("GNN", 26.0), ("MLP", 25.0), "c").held
    assert not vd.better(("GNN", 25.0), ("MLP", 25.0), "c").held
    assert vd.descending([("train", 28.6), ("test", 27.9), ("ood", 26.5)], "c").held
    v = vd.descending([("train", 28.6), ("test", 26.0), ("ood", 26.5)], "c")
    assert not v.held and "test 26.00 <= ood 26.50" in v.detail
