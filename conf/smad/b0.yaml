# Row B0: without velocity encoding (B1-B4: smad.tau_v=1|3|7|11 on the default).
defaults:
  - default
  - _self_
method: smad_b0
tau_v: 0
