# Gaussian graph (schema: src/smaga/graph/config.py). The profiles scale n_nodes (paper: 40k, row C4).
n_nodes: 8000
k: 6
symmetric: true
rho_a_scale: 1.0
