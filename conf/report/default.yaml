# The self-contained HTML report (schema and field docs: smaga.report.config.ReportConfig).
subjects: []
compare_split: test_pose
stills: 4
anim_frames: 32
anim_fps: 10.0
error_gain: 4.0
frame_height: 160
videos: [test_pose, ood]
video_crf: 23
