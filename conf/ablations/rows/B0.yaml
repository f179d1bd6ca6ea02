# B0: the full model with a velocity history of 0 frame(s); 0 = no velocity encoding (conf/smad/b0.yaml). B4 (tau_v = 11) is A4.
about: without velocity encoding
smad:
  tau_v: 0
