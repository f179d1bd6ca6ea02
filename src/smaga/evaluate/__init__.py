"""`smaga evaluate`: image, motion and 3D metrics of every method's renders (docs/evaluation.md)."""
