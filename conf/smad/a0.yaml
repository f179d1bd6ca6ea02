# Row A0: vanilla GNN + pose deformation (no physics prior, no k_ij, no edge features, no latent code).
defaults:
  - default
  - _self_
method: smad_a0
physics_reg: false
pin_damper: false
adaptive_stiffness: false
edge_features: false
latent_code: false
