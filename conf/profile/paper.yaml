# @package _global_
# GPU scale (the paper's sizes); expects device=cuda and gsplat.
profile:
  name: paper
device: cuda
synth:
  resolution: 512
  ssaa: 2
  max_frames_per_clip: 300
  settle_frames: 10
  blend_frames: 15
  augment_mirror: true
lbs:
  gaussians: {n_init: 50000, max_gaussians: 200000}
  skinning: {grid_resolution: 64}
  non_rigid: {hidden: 128, layers: 3, frequencies: 6, pose_latent: 32}
  densify: {every: 100, start: 0.05, stop: 0.5}
  train: {iterations: 30000, checkpoint_every: 2000, log_every: 50}
graph:
  n_nodes: 40000
  k: 8
smad:
  model: {latent: 128, steps: 10, pose_window: 8, pose_latent: 32, latent_code: 32}
  train: {iterations: 20000, warmup: 0.3, checkpoint_every: 1000, log_every: 50}  # GPU: most steps on dynamics
nerf4d:
  hull_resolution: 128
  plane_res: [64, 256]
  features: 16
  hidden: 128
  time_res: 150
  deform_res: 32
  iterations: 20000
  rays: 8192
  views_per_batch: 32
  samples: 64
distill:
  grid_resolution: 256
  time_samples: 0
  n_gaussians: 200000
  template_gaussians: 200000
