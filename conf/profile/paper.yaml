# @package _global_
# GPU scale (the paper's sizes); expects device=cuda and gsplat.
profile:
  name: paper
device: cuda
synth:
  resolution: 512
  ssaa: 2
  max_frames_per_clip: 300
  settle_frames: 30
  blend_frames: 15
