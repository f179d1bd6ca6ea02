# A1: A0 + the physical finite-difference regulariser (mass-spring-damper prior with global scalars).
about: + physical finite-difference regulariser
smad:
  physics_reg: true
  adaptive_stiffness: false
  edge_features: false
  latent_code: false
