"""`smaga report`: the self-contained HTML comparison of the evaluated methods (docs/evaluation.md)."""
