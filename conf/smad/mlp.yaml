# The autoregressive MLP deformer (same features and decoder, no message passing) in place of the GNN.
defaults:
  - default
  - _self_
method: smad_mlp
deformer: mlp
edge_features: false
