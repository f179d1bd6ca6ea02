# Body template (schema: src/smaga/template/config.py): SMPL's shaped body for SMPL poses, else anny
# fitted to the pose file's rest joints.
source: auto
smpl_model: ""
rig: cmu_mb
max_evaluations: 400
