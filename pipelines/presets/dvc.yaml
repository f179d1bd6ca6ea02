# Every preset of `presets.subjects` through the main pipeline's stages (`make presets`; docs/presets.md), then
# one table of all subjects. Each stage is its dvc.yaml twin with `--preset <name>` (the preset's subject config
# replaces `subject`) and the preset's name for `subject.name`; tests/presets/test_dvc.py holds the two files
# to that. Kept out of the root dvc.yaml so that `make run` builds the main subject only. `preset-tables` also
# reads the main subject's outputs, so run `make run` first. Paths are relative to the repo root.
vars:
  - ../../params.yaml
stages:
  prepare:
    foreach: ${presets.subjects}
    do:
      wdir: ../..
      cmd: smaga prepare --params params.yaml --preset ${key}
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/prepare.py
        - src/smaga/synth
        - src/smaga/extract
        - src/smaga/scene
        - src/smaga/render
        - src/smaga/body
        - src/smaga/io
        - data/raw
      params:
        - seed
        - presets.subjects.${key}
        - synth
        - extract
      outs:
        - ${paths.root}/data/prepared/${key}
      metrics:
        - ${paths.root}/reports/stages/prepare/${key}/summary.json:
            cache: false

  template:
    foreach: ${presets.subjects}
    do:
      wdir: ../..
      cmd: smaga template --params params.yaml --preset ${key}
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/template
        - src/smaga/extract
        - src/smaga/body
        - src/smaga/io
        - ${paths.root}/data/prepared/${key}/poses.npz
        - ${paths.root}/data/prepared/${key}/meta.json
      params:
        - presets.subjects.${key}.name
        - template
      outs:
        - ${paths.root}/data/template/${key}
      metrics:
        - ${paths.root}/reports/stages/template/${key}/summary.json:
            cache: false

  nerf4d:
    foreach: ${presets.subjects}
    do:
      wdir: ../..
      cmd: smaga nerf4d --params params.yaml --preset ${key}
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/nerf4d
        - src/smaga/body
        - src/smaga/io
        - ${paths.root}/data/prepared/${key}
      params:
        - seed
        - device
        - threads
        - presets.subjects.${key}.name
        - nerf4d
      outs:
        - ${paths.root}/models/nerf4d/${key}
      metrics:
        - ${paths.root}/reports/stages/nerf4d/${key}/summary.json:
            cache: false
        - ${paths.root}/reports/stages/nerf4d/${key}/dvclive/metrics.json:
            cache: false
      plots:
        - ${paths.root}/reports/stages/nerf4d/${key}/dvclive/plots/metrics:
            cache: false
            x: step

  distill:
    foreach: ${presets.subjects}
    do:
      wdir: ../..
      cmd: smaga distill --params params.yaml --preset ${key}
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/distill
        - src/smaga/nerf4d/__init__.py
        - src/smaga/nerf4d/config.py
        - src/smaga/nerf4d/field.py
        - src/smaga/nerf4d/hull.py
        - src/smaga/nerf4d/model.py
        - src/smaga/nerf4d/views.py
        - src/smaga/nerf4d/warp.py
        - src/smaga/scene
        - src/smaga/render
        - src/smaga/body
        - src/smaga/io
        - ${paths.root}/data/prepared/${key}
        - ${paths.root}/models/nerf4d/${key}
        - ${paths.root}/reports/stages/nerf4d/${key}/summary.json
        - ${paths.root}/data/template/${key}
        - src/smaga/template
      params:
        - seed
        - presets.subjects.${key}.name
        - distill
      outs:
        - ${paths.root}/data/canonical/${key}/gaussians.ply
        - ${paths.root}/data/canonical/${key}/template.ply
      metrics:
        - ${paths.root}/data/canonical/${key}/pgi_metrics.json:
            cache: false

  graph:
    foreach: ${presets.subjects}
    do:
      wdir: ../..
      cmd: smaga graph --params params.yaml --preset ${key}
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/paths.py
        - src/smaga/graph
        - src/smaga/body
        - src/smaga/io
        - ${paths.root}/data/canonical/${key}/gaussians.ply
      params:
        - presets.subjects.${key}.name
        - graph
      outs:
        - ${paths.root}/data/graph/${key}
      metrics:
        - ${paths.root}/reports/stages/graph/${key}/summary.json:
            cache: false

  train_smad:
    foreach: ${presets.subjects}
    do:
      wdir: ../..
      cmd: smaga train-smad --params params.yaml --preset ${key}
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/paths.py
        - src/smaga/smad
        - src/smaga/graph/__init__.py
        - src/smaga/graph/build.py
        - src/smaga/graph/io.py
        - src/smaga/render
        - src/smaga/body
        - src/smaga/io
        - ${paths.root}/data/prepared/${key}
        - ${paths.root}/data/graph/${key}
      params:
        - seed
        - device
        - threads
        - presets.subjects.${key}.name
        - smad
        - render
      outs:
        # no `persist`: a killed run's resume state lies beside this folder, not in it
        # (.<subject>.work-<fingerprint>/, smaga.io.outputs): DVC may delete the outputs before a rerun and run-cache them
        - ${paths.root}/models/${smad.method}/${key}
        - ${paths.root}/data/renders/${key}/${smad.method}
      metrics:
        - ${paths.root}/reports/stages/${smad.method}/${key}/summary.json:
            cache: false
        - ${paths.root}/reports/stages/${smad.method}/${key}/dvclive/metrics.json:
            cache: false
      plots:
        - ${paths.root}/reports/stages/${smad.method}/${key}/dvclive/plots/metrics:
            cache: false
            x: step

  train_c0:
    # C0 beside SMAD (conf/smad/c0.yaml over the params' smad), as in the main pipeline
    foreach: ${presets.subjects}
    do:
      wdir: ../..
      cmd: smaga train-smad --params params.yaml smad=c0 --preset ${key}
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/paths.py
        - src/smaga/smad
        - src/smaga/graph/__init__.py
        - src/smaga/graph/build.py
        - src/smaga/graph/io.py
        - src/smaga/render
        - src/smaga/body
        - src/smaga/io
        - ${paths.root}/data/prepared/${key}
        - ${paths.root}/data/graph/${key}
        - conf/smad/c0.yaml
      params:
        - seed
        - device
        - threads
        - presets.subjects.${key}.name
        - smad
        - render
      outs:
        # no `persist` (see train_smad)
        - ${paths.root}/models/smad_c0/${key}
        - ${paths.root}/data/renders/${key}/smad_c0
      metrics:
        - ${paths.root}/reports/stages/smad_c0/${key}/summary.json:
            cache: false
        - ${paths.root}/reports/stages/smad_c0/${key}/dvclive/metrics.json:
            cache: false
      plots:
        - ${paths.root}/reports/stages/smad_c0/${key}/dvclive/plots/metrics:
            cache: false
            x: step

  train_lbs:
    foreach: ${presets.subjects}
    do:
      wdir: ../..
      cmd: smaga train-lbs --params params.yaml --preset ${key}
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/lbs
        - src/smaga/template
        - src/smaga/render
        - src/smaga/body
        - src/smaga/io
        - ${paths.root}/data/prepared/${key}
        - ${paths.root}/data/template/${key}
      params:
        - seed
        - device
        - threads
        - presets.subjects.${key}.name
        - lbs
        - render
      outs:
        # no `persist` (see train_smad)
        - ${paths.root}/models/lbs/${key}
        - ${paths.root}/data/renders/${key}/lbs
      metrics:
        - ${paths.root}/reports/stages/lbs/${key}/summary.json:
            cache: false
        - ${paths.root}/reports/stages/lbs/${key}/dvclive/metrics.json:
            cache: false
      plots:
        - ${paths.root}/reports/stages/lbs/${key}/dvclive/plots/metrics:
            cache: false
            x: step

  # one stage per preset for every method of evaluate.methods (the main pipeline has one per method)
  evaluate:
    foreach: ${presets.subjects}
    do:
      wdir: ../..
      cmd: smaga evaluate --params params.yaml --preset ${key}
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/evaluate
        - src/smaga/scene
        - src/smaga/render
        - src/smaga/io
        - ${paths.root}/data/prepared/${key}
        - ${paths.root}/data/renders/${key}
      params:
        - presets.subjects.${key}.name
        - evaluate.methods
        - evaluate.splits
        - evaluate.mask_mode
        - evaluate.background
        - evaluate.crop
        - evaluate.crop_margin
        - evaluate.lpips
        - evaluate.lpips_net
        - evaluate.ssim
        - evaluate.lpips_proxy
        - evaluate.motion
        - evaluate.tracking_k
      outs:
        - ${paths.root}/reports/metrics/${key}

  preset-tables:
    wdir: ../..
    cmd: smaga preset-tables --params params.yaml
    deps:
      - src/smaga/__init__.py
      - src/smaga/_lazy.py
      - src/smaga/errors.py
      - src/smaga/runtime.py
      - src/smaga/presets
      - src/smaga/io
      - ${paths.root}/data/prepared
      - ${paths.root}/data/canonical
      - ${paths.root}/reports/stages/nerf4d
      - ${paths.root}/reports/stages/${smad.method}
      - ${paths.root}/reports/metrics
    params:
      - subject.name
      - subject.garment.kind
      - presets
      - evaluate.methods
      - smad.method
    outs:
      - ${paths.root}/reports/presets
