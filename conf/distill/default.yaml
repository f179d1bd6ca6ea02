# Personalised Gaussian initialisation (schema: smaga.distill.config.DistillConfig); profiles scale it.
grid_resolution: 128
time_samples: 32
threshold: 40.0
shell: 0.03
n_gaussians: 20000
template_gaussians: 20000
opacity: 0.1
eval_radius: 0.03
