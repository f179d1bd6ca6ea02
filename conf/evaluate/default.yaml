# Scoring of the renders (schema and field docs: smaga.evaluate.config.EvaluateConfig; docs/evaluation.md).
methods: [smad, lbs]
splits: [train, test_pose, test_view, ood]
mask_mode: full
background: black
crop: none
crop_margin: 4
lpips: auto
lpips_net: alex
ssim:
  win_size: 11
  gaussian_weights: true
  sigma: 1.5
  use_sample_covariance: false
lpips_proxy:
  scales: 3
  c: 0.0026
motion:
  spike_factor: 2.0
