"""SMAD: the secondary-motion-aware GNN deformer (docs/smad.md). `graph_network` is the learned core;
`simulator` wraps it with features, normalisation, integration and decoding."""
