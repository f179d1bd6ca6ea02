"""The paper's ablation tables (A, B, C, GNN vs MLP, extrapolation) as cached rows (docs/ablations.md)."""
