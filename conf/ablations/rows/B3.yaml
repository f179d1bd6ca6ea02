# B3: the full model with a velocity history of 7 frame(s). B4 (tau_v = 11) is A4.
about: tau_v = 7
smad:
  tau_v: 7
