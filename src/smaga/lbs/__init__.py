"""LBS baseline avatar (3DGS-Avatar / GART rigid path): `smaga train-lbs`; see docs/lbs.md."""
