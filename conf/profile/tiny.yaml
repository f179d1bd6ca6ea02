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
