# C0: without SMAD: the canonical nodes driven by the skeleton only (the same switches as conf/smad/c0.yaml).
about: without SMAD (skeleton-driven nodes)
smad:
  deformer: none
  tau_v: 0
  physics_reg: false
  pin_damper: false
  adaptive_stiffness: false
  edge_features: false
