# The subjects `make presets` runs through the pipeline besides the main `subject` (docs/presets.md): the
# other loose garments and the tight control. Each entry is conf/subject/<name>.yaml, composed whole.
defaults:
  - /subject@subjects.skirt_short: skirt_short
  - /subject@subjects.dress: dress
  - /subject@subjects.tight: tight
  - _self_
