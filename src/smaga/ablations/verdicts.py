"""Verdicts on the orderings the paper reports, as pure functions of (label, value) lists.

Every claim is strict: a tie does not hold (two equal PSNRs do not show that one component helps). Values are
"higher is better" (PSNR); each function returns a Verdict whose `detail` says which comparison decided it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Sequence

Values = Sequence[tuple[str, float]]  # (row label, metric value), in the table's order


@dataclass(frozen=True)
class Verdict:
    claim: str  # the paper's ordering, in words
    held: bool  # whether our numbers show it
    detail: str  # the comparison that decided it

    def as_dict(self) -> dict:
        return asdict(self)


def _check(values: Values, need: int, claim: str) -> Verdict | None:
    """A failed verdict when there are too few rows or a value is not finite; None when the values are usable."""
    if len(values) < need:
        return Verdict(claim, False, f"needs at least {need} rows, got {len(values)}")
    bad = [label for label, v in values if not math.isfinite(v)]
    return Verdict(claim, False, f"no finite value for {', '.join(bad)}") if bad else None


def _fmt(values: Values) -> str:
    return ", ".join(f"{label} {v:.2f}" for label, v in values)


def monotone(values: Values, claim: str) -> Verdict:
    """Each row strictly better than the one before it (table A: every component adds)."""
    if (v := _check(values, 2, claim)) is not None:
        return v
    drops = [f"{a} {x:.2f} -> {b} {y:.2f}" for (a, x), (b, y) in zip(values, values[1:]) if not y > x]
    if drops:
        return Verdict(claim, False, f"{len(drops)} of {len(values) - 1} steps do not improve: {'; '.join(drops)}")
    return Verdict(claim, True, f"every step improves: {_fmt(values)}")


def worst(values: Values, label: str, claim: str) -> Verdict:
    """Row `label` strictly below every other row (table B: no velocity encoding is worst)."""
    if (v := _check(values, 2, claim)) is not None:
        return v
    mine = dict(values).get(label)
    if mine is None:
        return Verdict(claim, False, f"no row {label}")
    others = [(a, x) for a, x in values if a != label]
    best_other = min(others, key=lambda r: r[1])
    if mine < best_other[1]:
        return Verdict(claim, True, f"{label} {mine:.2f} < lowest other {best_other[0]} {best_other[1]:.2f}")
    return Verdict(claim, False, f"{label} {mine:.2f} is not below {best_other[0]} {best_other[1]:.2f}")


def sweet_spot(values: Values, claim: str) -> Verdict:
    """The best row is strictly inside a capacity sweep (ordered by capacity) and strictly beats both ends."""
    if (v := _check(values, 3, claim)) is not None:
        return v
    scores = [x for _, x in values]
    top = max(scores)
    best = [i for i, x in enumerate(scores) if x == top]
    i = best[0]
    label = values[i][0]
    if len(best) > 1:
        return Verdict(claim, False, f"tie for the best between {', '.join(values[j][0] for j in best)}")
    if i == 0 or i == len(values) - 1:
        end = "smallest" if i == 0 else "largest"
        return Verdict(claim, False, f"best is the {end} capacity, {label} {top:.2f}: {_fmt(values)}")
    return Verdict(claim, True, f"best at {label} {top:.2f}, above {values[0][0]} {scores[0]:.2f} and "
                                f"{values[-1][0]} {scores[-1]:.2f}")


def better(a: tuple[str, float], b: tuple[str, float], claim: str) -> Verdict:
    """Row a strictly better than row b (GNN vs MLP out of distribution)."""
    if (v := _check([a, b], 2, claim)) is not None:
        return v
    held = a[1] > b[1]
    op = ">" if held else "<="
    return Verdict(claim, held, f"{a[0]} {a[1]:.2f} {op} {b[0]} {b[1]:.2f}")


def descending(values: Values, claim: str) -> Verdict:
    """Values strictly decreasing in the given order (train > test > OOD)."""
    if (v := _check(values, 2, claim)) is not None:
        return v
    rises = [f"{a} {x:.2f} <= {b} {y:.2f}" for (a, x), (b, y) in zip(values, values[1:]) if not x > y]
    if rises:
        return Verdict(claim, False, "; ".join(rises))
    return Verdict(claim, True, " > ".join(f"{a} {x:.2f}" for a, x in values))
