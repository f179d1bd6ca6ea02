# The CPU ablation budget (profile=default, what `make ablations` runs): 15 rows plus the upstream pipeline in
# 90 minutes on 2 cores for one subject (measured in docs/ablations.md). Rows keep the default model; they get
# a smaller graph (the image of the paper's 40k nodes), shorter rollout windows and fewer iterations.
graph:
  n_nodes: 500
smad:
  train:
    iterations: 200
    window_end: 4
    checkpoint_every: 50
