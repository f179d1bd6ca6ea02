# Scoring of the renders (schema and field docs: smaga.evaluate.config.EvaluateConfig; docs/evaluation.md).
# smad first, lbs second: the report's spike comparison and the presets' gain bar read SMAD against LBS
methods: [smad, lbs, smad_c0]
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
tracking_k: 4
