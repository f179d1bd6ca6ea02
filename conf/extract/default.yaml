# Real video / image folder / dataset layout -> prepared subject (schema: smaga.extract.config.ExtractConfig).
# Users run: smaga extract subject=custom subject.name=NAME extract.source=KIND extract.input=PATH
source: video
input: ""  # required: the video file, image folder or dataset folder
split: default
camera: ""
start: 0
end: -1
stride: 1
max_frames: 0
holdout: 0.0
takes: ""  # a JSON of the input's takes (sequences, splits, unscored frames); replaces selection and holdout
test_view_every: 30
linear: false
fps: 0.0
fov_deg: 50.0
camera_distance: 3.0
camera_height: 1.0
allow_pickle: false  # ZJU-MoCap, 4D-Dress and SMPL .pkl files are pickles (they can run code): opt in
crop: true
crop_margin: 0.1
resolution: ${synth.resolution}  # the profile's image side
mask:
  method: auto
  path: ""
  background: ""
  background_frames: []
  threshold: 0.15
  key_color: [0.0, 1.0, 0.0]
  key_threshold: 0.3
  open_radius: 1
  close_radius: 2
  min_object_area: 64
  max_hole_area: 256
  min_area_fraction: 0.001
poses:
  file: ""
  smpl_model: ""
