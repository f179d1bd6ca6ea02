# A2: A1 + adaptive spring stiffness k_ij (per-edge / per-node physics parameters).
about: + adaptive spring stiffness k_ij
smad:
  physics_reg: true
  adaptive_stiffness: true
  edge_features: false
  latent_code: false
