# MLP: the autoregressive MLP deformer (same features and decoder, no message passing), as conf/smad/mlp.yaml.
about: autoregressive MLP deformer (no message passing)
smad:
  deformer: mlp
  edge_features: false
