# SMAD deformer, the paper's full model (rows A4 / B4 / C4). Schema and the row -> field map:
# src/smaga/smad/config.py. Variants: conf/smad/<row>.yaml (smad=a0, smad=b0, smad=c0, smad=mlp).
method: smad
deformer: gnn
tau_v: 11
physics_reg: true
adaptive_stiffness: true
edge_features: true
latent_code: true
learn_skinning: true
learn_gaussians: true
learn_positions: true
pin_damper: true
prior_forces: false
mobility: true
mobility_init: 0.1
integrator: semi_implicit
max_residual: 0.3
bone_k: 4
bone_sigma: 0.1
lambda_iso: 0.1
iso_saturation: 1.0
lambda_damp: 0.01
lambda_fd: 0.01
model:
  latent: 32
  mlp_layers: 2
  steps: 3
  pose_window: 4
  pose_latent: 16
  latent_code: 16
physics:
  frequency_hz: 2.0
  damping_ratio: 0.3
train:
  iterations: 3100
  warmup: 0.95
  window_start: 1
  window_end: 8
  window_ramp: 0.3
  lr: 0.001
  lr_appearance: 0.005
  lr_physics: 0.05
  lr_colour: 0.0025
  lr_opacity: 0.05
  lr_scale: 0.005
  lr_rotation: 0.001
  lr_position: 0.0002
  lr_decay: 0.1
  grad_clip: 1.0
  trajectory_knots: 0
  lr_trajectory: 0.001
  lambda_traj: 1.0
  noise_std: 0.02
  checkpoint_every: 100
  log_every: 10
