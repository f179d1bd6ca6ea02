# @package _global_
# CI-sized: seconds per stage. Exercises every code path, measures nothing.
profile:
  name: tiny
synth:
  resolution: 32
  ssaa: 2
  max_frames_per_clip: 8
  settle_frames: 4
  blend_frames: 3
  substeps: 4
  n_test_views: 3
  test_view_stride: 4
  augment_speeds: []
  garment_rings: 6
  garment_segments: 16
lbs:
  gaussians: {n_init: 400, max_gaussians: 800}
  skinning: {grid_resolution: 8}
  non_rigid: {hidden: 16, layers: 1, frequencies: 2, pose_latent: 4}
  densify: {every: 10, start: 0.2, stop: 0.7}
  train: {iterations: 40, checkpoint_every: 20, log_every: 5}
graph:
  n_nodes: 150
  k: 6
smad:
  model: {latent: 16, steps: 1, pose_window: 2, pose_latent: 4, latent_code: 4}
  train: {iterations: 12, window_end: 3, checkpoint_every: 6, log_every: 3}
nerf4d:
  hull_resolution: 32
  plane_res: [16, 48]
  time_res: 8
  deform_res: 8
  iterations: 120
  rays: 512
  views_per_batch: 8
  samples: 16
  log_every: 20
distill:
  grid_resolution: 48
  time_samples: 4
  n_gaussians: 800
  template_gaussians: 800
