# Personalised Gaussian initialisation (schema: smaga.distill.config.DistillConfig); profiles scale it.
grid_resolution: 128
time_samples: 32
threshold: 5.0
shell: 0.0
surface_band: 0.03
surface_frames: 32
surface_samples: 48
carve_margin: 0.03
carve_fraction: 0.5
carve_quantile: 0.1
hidden_fraction: 0.9
silhouette_fraction: 0.95
silhouette_dilate_px: 1
n_gaussians: 20000
template_gaussians: 20000
opacity: 0.1
eval_radius: 0.03
