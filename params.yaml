seed: 0
device: cpu
threads: 0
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
    shear_compliance: 0.0001
    damping: 0.02
    mass_per_area: 0.2
    tether_compliance: 0.0
    clearance: 0.012
    thickness: 0.008
    preroll: 2.0
  motion:
    train:
    - walk
    - run
    - jump
    - kick
    - punch
    - dance_a
    test_pose:
    - dance_b
    - spin
    ood:
    - spinkick
    ood_speed: 1.0
synth:
  resolution: 256
  ssaa: 2
  fps: 30.0
  max_frames_per_clip: 150
  settle_frames: 6
  blend_frames: 10
  substeps: 8
  n_test_views: 3
  test_view_stride: 8
  margin: 0.06
  follow: true
  augment_speeds:
  - 0.8
  augment_mirror: false
  remove_drift: true
  garment_rings: 24
  garment_segments: 64
  rig: cmu_mb
extract:
  source: video
  input: ''
  split: default
  camera: ''
  start: 0
  end: -1
  stride: 1
  max_frames: 0
  holdout: 0.0
  takes: ''
  test_view_every: 30
  linear: false
  fps: 0.0
  fov_deg: 50.0
  camera_distance: 3.0
  camera_height: 1.0
  allow_pickle: false
  crop: true
  crop_margin: 0.1
  resolution: 256
  mask:
    method: auto
    path: ''
    background: ''
    background_frames: []
    threshold: 0.15
    key_color:
    - 0.0
    - 1.0
    - 0.0
    key_threshold: 0.3
    open_radius: 1
    close_radius: 2
    min_object_area: 64
    max_hole_area: 256
    min_area_fraction: 0.001
  poses:
    file: ''
    smpl_model: ''
nerf4d:
  skin_k: 4
  skin_sigma: 0.08
  bbox_margin: 0.45
  hull_resolution: 64
  hull_min_fraction: 0.85
  hull_dilate_px: 2
  hull_mask_threshold: 0.5
  plane_res:
  - 32
  - 96
  features: 8
  hidden: 64
  time_res: 64
  deform_res: 16
  iterations: 2000
  rays: 1024
  views_per_batch: 16
  samples: 24
  bg_fraction: 0.2
  heading_balance: 1.0
  heading_bins: 12
  lr: 0.02
  lr_final_ratio: 0.05
  w_rgb: 1.0
  w_alpha: 1.0
  w_sparsity: 0.002
  w_binary: 0.05
  binary_start: 0.3
  w_occlusion: 0.05
  w_tv: 0.0005
  w_time_smooth: 0.001
  w_time_l1: 0.05
  w_deform: 10.0
  w_deform_tv: 1.0
  w_deform_time: 1.0
  iou_stride: 16
  log_every: 50
distill:
  grid_resolution: 128
  time_samples: 32
  threshold: 5.0
  surface_band: 0.03
  surface_frames: 32
  surface_samples: 48
  carve_margin: 0.03
  carve_fraction: 0.7
  carve_quantile: 0.1
  hidden_fraction: 0.9
  silhouette_fraction: 0.95
  silhouette_dilate_px: 1
  silhouette_balance: 1.0
  silhouette_bins: 12
  n_gaussians: 20000
  template_gaussians: 20000
  opacity: 0.1
  eval_radius: 0.03
template:
  source: auto
  smpl_model: ''
  rig: cmu_mb
  max_evaluations: 400
lbs:
  canonical_frame: 0
  resume: true
  render_splits:
  - train
  - test_pose
  - test_view
  - ood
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
    lr: 0.001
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
    lr_means: 0.00016
    lr_means_final: 1.6e-06
    lr_scales: 0.005
    lr_quats: 0.001
    lr_opacity: 0.05
    lr_colors: 0.01
    lr_skinning: 0.01
    checkpoint_every: 500
    log_every: 20
graph:
  n_nodes: 8000
  k: 6
  symmetric: true
  rho_a_scale: 1.0
smad:
  method: smad
  deformer: gnn
  tau_v: 11
  physics_reg: true
  adaptive_stiffness: true
  edge_features: true
  latent_code: true
  learn_skinning: true
  learn_gaussians: true
  learn_positions: true
  pin_damper: true
  prior_forces: false
  mobility: true
  mobility_init: 0.1
  integrator: semi_implicit
  max_residual: 0.3
  bone_k: 4
  bone_sigma: 0.1
  lambda_iso: 0.1
  iso_saturation: 1.0
  lambda_damp: 0.01
  lambda_fd: 0.01
  model:
    latent: 32
    mlp_layers: 2
    steps: 3
    pose_window: 4
    pose_latent: 16
    latent_code: 16
  physics:
    frequency_hz: 2.0
    damping_ratio: 0.3
  train:
    iterations: 3100
    warmup: 0.95
    window_start: 1
    window_end: 8
    window_ramp: 0.3
    lr: 0.001
    lr_appearance: 0.005
    lr_physics: 0.05
    lr_colour: 0.0025
    lr_opacity: 0.05
    lr_scale: 0.005
    lr_rotation: 0.001
    lr_position: 0.0002
    lr_decay: 0.1
    grad_clip: 1.0
    trajectory_knots: 0
    lr_trajectory: 0.001
    lambda_traj: 1.0
    noise_std: 0.02
    checkpoint_every: 100
    log_every: 10
evaluate:
  methods:
  - smad
  - lbs
  - smad_c0
  splits:
  - train
  - test_pose
  - test_view
  - ood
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
report:
  subjects: []
  compare_split: test_pose
  stills: 4
  anim_frames: 32
  anim_fps: 10.0
  error_gain: 4.0
  frame_height: 160
  videos:
  - test_pose
  - ood
  video_crf: 23
render:
  backend: auto
  tile_size: 8
  mode: classic
  eps2d: 0.3
  near_plane: 0.01
  far_plane: 10000000000.0
ablations:
  rows:
    A0:
      about: base (vanilla GNN + pose deformation)
      smad:
        physics_reg: false
        pin_damper: false
        adaptive_stiffness: false
        edge_features: false
        latent_code: false
      paper_nodes: null
    A1:
      about: + physical finite-difference regulariser
      smad:
        physics_reg: true
        adaptive_stiffness: false
        edge_features: false
        latent_code: false
      paper_nodes: null
    A2:
      about: + adaptive spring stiffness k_ij
      smad:
        physics_reg: true
        adaptive_stiffness: true
        edge_features: false
        latent_code: false
      paper_nodes: null
    A3:
      about: + message passing with edge features
      smad:
        physics_reg: true
        adaptive_stiffness: true
        edge_features: true
        latent_code: false
      paper_nodes: null
    A4:
      about: full model (+ latent code z_i)
      smad: {}
      paper_nodes: null
    B0:
      about: without velocity encoding
      smad:
        tau_v: 0
      paper_nodes: null
    B1:
      about: tau_v = 1
      smad:
        tau_v: 1
      paper_nodes: null
    B2:
      about: tau_v = 3
      smad:
        tau_v: 3
      paper_nodes: null
    B3:
      about: tau_v = 7
      smad:
        tau_v: 7
      paper_nodes: null
    C0:
      about: without SMAD (skeleton-driven nodes)
      smad:
        deformer: none
        tau_v: 0
        physics_reg: false
        pin_damper: false
        adaptive_stiffness: false
        edge_features: false
      paper_nodes: null
    C1:
      about: M = 5000 (paper scale)
      smad: {}
      paper_nodes: 5000
    C2:
      about: M = 10000 (paper scale)
      smad: {}
      paper_nodes: 10000
    C3:
      about: M = 20000 (paper scale)
      smad: {}
      paper_nodes: 20000
    C5:
      about: M = 100000 (paper scale)
      smad: {}
      paper_nodes: 100000
    MLP:
      about: autoregressive MLP deformer (no message passing)
      smad:
        deformer: mlp
        edge_features: false
      paper_nodes: null
  row: ''
  budget:
    smad:
      train:
        iterations: 600
        warmup: 0.5
        window_end: 6
        checkpoint_every: 100
    graph:
      n_nodes: 1000
  split: test_pose
presets:
  subjects:
    skirt_short:
      name: skirt_short
      kind: synthetic
      phenotype:
        gender: 0.0
        age: 0.3
        muscle: 0.4
        weight: 0.4
        height: 0.4
        proportions: 0.5
      garment:
        kind: skirt
        length: 0.3
        flare: 1.5
        stretch_compliance: 1.0e-07
        bend_compliance: 0.0001
        shear_compliance: 0.0001
        damping: 0.03
        mass_per_area: 0.25
        tether_compliance: 0.0
        clearance: 0.012
        thickness: 0.008
        preroll: 2.0
      motion:
        train:
        - walk
        - run
        - jump
        - kick
        - punch
        - dance_a
        test_pose:
        - dance_b
        - spin
        ood:
        - spinkick
        ood_speed: 1.0
    dress:
      name: dress
      kind: synthetic
      phenotype:
        gender: 1.0
        age: 0.5
        muscle: 0.5
        weight: 0.6
        height: 0.6
        proportions: 0.5
      garment:
        kind: dress
        length: 0.7
        flare: 2.2
        stretch_compliance: 1.0e-07
        bend_compliance: 0.01
        shear_compliance: 0.0003
        damping: 0.01
        mass_per_area: 0.15
        tether_compliance: 0.0
        clearance: 0.012
        thickness: 0.008
        preroll: 2.0
      motion:
        train:
        - walk
        - run
        - jump
        - kick
        - punch
        - dance_a
        test_pose:
        - dance_b
        - spin
        ood:
        - spinkick
        ood_speed: 1.0
    tight:
      name: tight
      kind: synthetic
      phenotype:
        gender: 0.5
        age: 0.5
        muscle: 0.6
        weight: 0.4
        height: 0.5
        proportions: 0.5
      garment:
        kind: tight
        length: 0.25
        flare: 1.0
        stretch_compliance: 1.0e-08
        bend_compliance: 1.0e-05
        shear_compliance: 1.0e-06
        damping: 0.5
        mass_per_area: 0.2
        tether_compliance: 0.1
        clearance: 0.012
        thickness: 0.008
        preroll: 2.0
      motion:
        train:
        - walk
        - run
        - jump
        - kick
        - punch
        - dance_a
        test_pose:
        - dance_b
        - spin
        ood:
        - spinkick
        ood_speed: 1.0
animate:
  methods:
  - smad
  motion: ''
  camera: cam00
  out: ''
  speed: 1.0
  max_frames: 0
  rest_prefix: true
  remove_drift: true
  ply: true
  y_up: false
  video: true
  crf: 18
  ground_truth: false
  margin: 0.06
