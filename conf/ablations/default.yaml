# The ablation study (schema: src/smaga/ablations/config.py; docs/ablations.md). One file per row under rows/;
# adding a row = a file there plus a line here (dvc.yaml runs one cached stage per row: ablate@<name>).
defaults:
  - rows@rows.A0: A0
  - rows@rows.A1: A1
  - rows@rows.A2: A2
  - rows@rows.A3: A3
  - rows@rows.A4: A4
  - rows@rows.B0: B0
  - rows@rows.B1: B1
  - rows@rows.B2: B2
  - rows@rows.B3: B3
  - rows@rows.C0: C0
  - rows@rows.C1: C1
  - rows@rows.C2: C2
  - rows@rows.C3: C3
  - rows@rows.C5: C5
  - rows@rows.MLP: MLP
  # the rows' budget follows the profile (conf/ablations/budget/<profile>.yaml; a new profile needs one)
  - budget: ${profile}
  - _self_
row: ""
split: test_pose
