# `smaga animate` (schema: src/smaga/animate/config.py; docs/animate.md): trained avatars driven by a new
# motion. The CLI takes the short forms motion=, method=, methods=, camera=, ground_truth=, out=.
methods: [smad]
motion: ""
camera: cam00
out: ""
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
