# B2: the full model with a velocity history of 3 frame(s). B4 (tau_v = 11) is A4.
about: tau_v = 3
smad:
  tau_v: 3
