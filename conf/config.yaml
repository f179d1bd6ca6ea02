# Root of the Hydra tree. Each stage is a config group; `profile` (last) scales every stage at once.
# Schemas: src/smaga/config.py (root) and src/smaga/<stage>/config.py (one per group).
defaults:
  - _self_
  - paths: default
  - subject: skirt_long
  - synth: default
  - evaluate: default
  - report: default
  - extract: default
  - nerf4d: default
  - distill: default
  - template: default
  - lbs: default
  - graph: default
  - smad: default
  - render: default
  - ablations: default
  - presets: default
  - animate: default
  - profile: default
  - override hydra/job_logging: stdout

seed: 0
device: cpu
# torch threads: 0 = the CPUs this job may use (SLURM_CPUS_PER_TASK, else the affinity mask); N = exactly N
threads: 0

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
  sweep:
    dir: ${paths.root}/multirun
