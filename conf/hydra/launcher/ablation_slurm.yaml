# One ablation row per SLURM job at the paper profile (docs/ablations.md, "On a cluster"):
#   smaga ablate -m hydra/launcher=ablation_slurm profile=paper hydra.launcher.partition=<yours> \
#       'ablations.row=A0,A1,A2,A3,A4,B0,B1,B2,B3,C0,C1,C2,C3,C5,MLP'
# Everything else of the plugin's submitit_slurm applies unchanged; override any field with hydra.launcher.<key>.
defaults:
  - submitit_slurm
  - _self_
timeout_min: 720  # a paper-scale row (20k iterations, 40k nodes) on one GPU, with margin
cpus_per_task: 8
gpus_per_node: 1
tasks_per_node: 1
mem_gb: 64
# a timed-out row is requeued (the same command) and resumes from train-smad's last checkpoint, kept in
# data/ablations/<subject>/.<row>.work-resume/ (smaga.ablations.stage); three tries, then it fails
max_num_timeout: 3
