# A0: vanilla GNN + pose deformation: no physics prior, no k_ij, no edge features, no latent code
# (the same switches as conf/smad/a0.yaml; tests/ablations check the two agree).
about: base (vanilla GNN + pose deformation)
smad:
  physics_reg: false
  pin_damper: false
  adaptive_stiffness: false
  edge_features: false
  latent_code: false
