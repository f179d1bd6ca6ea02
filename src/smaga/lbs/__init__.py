"""LBS baseline avatar (3DGS-Avatar / GART rigid path): `smaga train-lbs`; see docs/lbs.md.

No other stage imports the baseline: what it hands on are files (its renders under data/renders/<subject>/lbs/,
scored by `smaga evaluate`), so its public API is empty.
"""

__all__: list[str] = []
