# A3: A2 + message passing with edge features (relative displacement, rest length, strain).
about: + message passing with edge features
smad:
  physics_reg: true
  adaptive_stiffness: true
  edge_features: true
  latent_code: false
