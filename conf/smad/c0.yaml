# Row C0: without SMAD: the canonical nodes driven by the skeleton only (learned skinning and appearance).
defaults:
  - default
  - _self_
method: smad_c0
deformer: none
tau_v: 0
physics_reg: false
pin_damper: false
adaptive_stiffness: false
edge_features: false
