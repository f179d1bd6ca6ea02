# A4: the full model (+ latent code z_i): no overrides. It also stands in as B4 (tau_v = 11), C4 (M = 40k) and
# the GNN line of the extrapolation table: the paper's B4 and C4 are this configuration, with the same numbers.
about: full model (+ latent code z_i)
