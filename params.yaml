seed: 0
device: cpu
threads: 2
paths:
  root: .
profile:
  name: default
subject:
  name: skirt_long
  kind: synthetic
  phenotype:
    gender: 0.0
    age: 0.5
    muscle: 0.5
    weight: 0.5
    height: 0.5
    proportions: 0.5
  garment:
    kind: skirt
    length: 0.55
    flare: 1.9
    stretch_compliance: 1.0e-07
    bend_compliance: 0.001
    damping: 0.02
    mass_per_area: 0.2
  motion:
    train:
    - spin
    - dance_a
    test_pose:
    - dance_b
    ood:
    - spinkick
    ood_speed: 1.0
synth:
  resolution: 128
  ssaa: 3
  fps: 30.0
  max_frames_per_clip: 60
  settle_frames: 15
  blend_frames: 10
  substeps: 8
  n_test_views: 3
  test_view_stride: 4
  rig: cmu_mb
