# The benchmark generator (schema: smaga.synth.config.SynthConfig); profiles scale it.
# docs/prepared_subject.md ("The embedded benchmark") gives the reason for each choice.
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
augment_speeds: [0.8]
augment_mirror: false
remove_drift: true
follow: true
garment_rings: 24
garment_segments: 64
rig: cmu_mb
