# LBS baseline (schema and field docs: smaga.lbs.config.LbsConfig; docs/lbs.md). Default profile: 2-core CPU.
canonical_frame: 0
resume: true
render_splits: [train, test_pose, test_view, ood]
gaussians:
  n_init: 8000
  init_opacity: 0.9
  init_scale_factor: 1.0
  max_gaussians: 15000
skinning:
  mode: field
  grid_resolution: 32
  padding: 0.1
  init_temperature: 20.0
  reg_weight: 1.0
  reg_samples: 2048
non_rigid:
  enabled: true
  hidden: 64
  layers: 2
  frequencies: 4
  pose_latent: 16
  reg_weight: 1.0
  lr: 1.0e-3
densify:
  enabled: true
  start: 0.1
  stop: 0.6
  every: 100
  grad_threshold: 0.0002
  split_scale: 0.01
  prune_opacity: 0.02
train:
  iterations: 2500
  lr_means: 1.6e-4
  lr_means_final: 1.6e-6
  lr_scales: 5.0e-3
  lr_quats: 1.0e-3
  lr_opacity: 5.0e-2
  lr_colors: 1.0e-2
  lr_skinning: 1.0e-2
  checkpoint_every: 500
  log_every: 20
