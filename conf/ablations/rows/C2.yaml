# C2: the full model with the paper's M = 10000 nodes, scaled to the profile by graph.n_nodes / 40000
# (smaga.ablations.rows.row_nodes). C4 (M = 40k) is A4.
about: M = 10000 (paper scale)
paper_nodes: 10000
