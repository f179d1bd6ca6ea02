# B1: the full model with a velocity history of 1 frame(s). B4 (tau_v = 11) is A4.
about: tau_v = 1
smad:
  tau_v: 1
