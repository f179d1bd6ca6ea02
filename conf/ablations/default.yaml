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
  - _self_
row: ""
# The rows' training budget under the CPU profiles: each row trains this fraction of smad.train.iterations, so
# the 15 rows of `make ablations` fit in 90 minutes on 2 cores (docs/ablations.md). The paper profile sets 1.0.
train_fraction: 0.2
split: test_pose
