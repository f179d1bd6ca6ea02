# The benchmark generator (schema: smaga.synth.config.SynthConfig); profiles scale it.
resolution: 128
ssaa: 3
fps: 30.0
max_frames_per_clip: 60
settle_frames: 15
blend_frames: 10
substeps: 8
n_test_views: 3
test_view_stride: 4
margin: 0.06
garment_rings: 24
garment_segments: 64
rig: cmu_mb
