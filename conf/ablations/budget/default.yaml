# The CPU ablation budget (profile=default, what `make ablations` runs): 15 rows plus the upstream pipeline in
# 90 minutes on 2 cores for one subject (measured in docs/ablations.md). Rows keep the default model; they get
# a smaller graph (the image of the paper's 40k nodes), shorter rollout windows and fewer iterations, half of
# them rollout windows (the default schedule's 95 % warm-up would leave the deformer rows nothing to differ by).
graph:
  n_nodes: 1000
smad:
  train:
    iterations: 600
    warmup: 0.5
    window_end: 6
    checkpoint_every: 100
