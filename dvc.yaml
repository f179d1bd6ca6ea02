# The pipeline. Each stage runs `smaga <verb> --params params.yaml` (params.yaml = conf/ composed by
# `make params`, or by `dvc exp run -S ...`), lists its own code as a dependency and only the params it reads.
stages:
  prepare:
    # synth (subject.kind=synthetic, the default) or extract (subject.kind=extracted, input under data/raw/)
    cmd: smaga prepare --params params.yaml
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
      - subject
      - synth
      - extract
    outs:
      - ${paths.root}/data/prepared/${subject.name}
    metrics:
      - ${paths.root}/reports/stages/prepare/${subject.name}/summary.json:
          cache: false

  template:
    # the body template (anny fitted to poses.npz's rest joints): what the LBS baseline binds to and PGI is
    # compared with; read from the pose file alone, never from gt/
    cmd: smaga template --params params.yaml
    deps:
      - src/smaga/__init__.py
      - src/smaga/_lazy.py
      - src/smaga/errors.py
      - src/smaga/runtime.py
      - src/smaga/template
      - src/smaga/extract
      - src/smaga/body
      - src/smaga/io
      - ${paths.root}/data/prepared/${subject.name}/poses.npz
      - ${paths.root}/data/prepared/${subject.name}/meta.json
    params:
      - subject.name
      - template
    outs:
      - ${paths.root}/data/template/${subject.name}
    metrics:
      - ${paths.root}/reports/stages/template/${subject.name}/summary.json:
          cache: false

  nerf4d:
    cmd: smaga nerf4d --params params.yaml
    deps:
      - src/smaga/__init__.py
      - src/smaga/_lazy.py
      - src/smaga/errors.py
      - src/smaga/runtime.py
      - src/smaga/nerf4d
      - src/smaga/body
      - src/smaga/io
      - ${paths.root}/data/prepared/${subject.name}
    params:
      - seed
      - device
      - threads
      - subject.name
      - nerf4d
    outs:
      - ${paths.root}/models/nerf4d/${subject.name}
    metrics:
      - ${paths.root}/reports/stages/nerf4d/${subject.name}/summary.json:
          cache: false
      - ${paths.root}/reports/stages/nerf4d/${subject.name}/dvclive/metrics.json:
          cache: false
    plots:
      - ${paths.root}/reports/stages/nerf4d/${subject.name}/dvclive/plots/metrics:
          cache: false
          x: step

  distill:
    cmd: smaga distill --params params.yaml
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
      - ${paths.root}/data/prepared/${subject.name}
      - ${paths.root}/models/nerf4d/${subject.name}
      - ${paths.root}/reports/stages/nerf4d/${subject.name}/summary.json
      - ${paths.root}/data/template/${subject.name}
      - src/smaga/template
    params:
      - seed
      - subject.name
      - distill
    outs:
      - ${paths.root}/data/canonical/${subject.name}/gaussians.ply
      - ${paths.root}/data/canonical/${subject.name}/template.ply
    metrics:
      - ${paths.root}/data/canonical/${subject.name}/pgi_metrics.json:
          cache: false

  graph:
    cmd: smaga graph --params params.yaml
    deps:
      - src/smaga/__init__.py
      - src/smaga/_lazy.py
      - src/smaga/errors.py
      - src/smaga/runtime.py
      - src/smaga/paths.py
      - src/smaga/graph
      - src/smaga/body
      - src/smaga/io
      - ${paths.root}/data/canonical/${subject.name}/gaussians.ply
    params:
      - subject.name
      - graph
    outs:
      - ${paths.root}/data/graph/${subject.name}
    metrics:
      - ${paths.root}/reports/stages/graph/${subject.name}/summary.json:
          cache: false

  train_smad:
    cmd: smaga train-smad --params params.yaml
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
      - ${paths.root}/data/prepared/${subject.name}
      - ${paths.root}/data/graph/${subject.name}
    params:
      - seed
      - device
      - threads
      - subject.name
      - smad
      - render
    outs:
      # no `persist`: a killed run's resume state lies beside this folder, not in it
      # (.<subject>.work-<fingerprint>/, smaga.io.outputs): DVC may delete the outputs before a rerun and run-cache them
      - ${paths.root}/models/${smad.method}/${subject.name}
      - ${paths.root}/data/renders/${subject.name}/${smad.method}
    metrics:
      - ${paths.root}/reports/stages/${smad.method}/${subject.name}/summary.json:
          cache: false
      - ${paths.root}/reports/stages/${smad.method}/${subject.name}/dvclive/metrics.json:
          cache: false
    plots:
      - ${paths.root}/reports/stages/${smad.method}/${subject.name}/dvclive/plots/metrics:
          cache: false
          x: step

  train_c0:
    # C0, the control that isolates the deformer: PGI's Gaussians driven by the skeleton alone (conf/smad/c0.yaml
    # over the params' smad), trained and rendered like SMAD
    cmd: smaga train-smad --params params.yaml smad=c0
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
      - ${paths.root}/data/prepared/${subject.name}
      - ${paths.root}/data/graph/${subject.name}
      - conf/smad/c0.yaml
    params:
      - seed
      - device
      - threads
      - subject.name
      - smad
      - render
    outs:
      # no `persist` (see train_smad)
      - ${paths.root}/models/smad_c0/${subject.name}
      - ${paths.root}/data/renders/${subject.name}/smad_c0
    metrics:
      - ${paths.root}/reports/stages/smad_c0/${subject.name}/summary.json:
          cache: false
      - ${paths.root}/reports/stages/smad_c0/${subject.name}/dvclive/metrics.json:
          cache: false
    plots:
      - ${paths.root}/reports/stages/smad_c0/${subject.name}/dvclive/plots/metrics:
          cache: false
          x: step

  train_lbs:
    cmd: smaga train-lbs --params params.yaml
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
      - ${paths.root}/data/prepared/${subject.name}
      - ${paths.root}/data/template/${subject.name}
    params:
      - seed
      - device
      - threads
      - subject.name
      - lbs
      - render
    outs:
      # no `persist` (see train_smad)
      - ${paths.root}/models/lbs/${subject.name}
      - ${paths.root}/data/renders/${subject.name}/lbs
    metrics:
      - ${paths.root}/reports/stages/lbs/${subject.name}/summary.json:
          cache: false
      - ${paths.root}/reports/stages/lbs/${subject.name}/dvclive/metrics.json:
          cache: false
    plots:
      - ${paths.root}/reports/stages/lbs/${subject.name}/dvclive/plots/metrics:
          cache: false
          x: step

  evaluate:
    foreach: ${evaluate.methods}
    do:
      cmd: smaga evaluate --params params.yaml "evaluate.methods=[${item}]"
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/evaluate
        - src/smaga/scene
        - src/smaga/render
        - src/smaga/io
        - ${paths.root}/data/prepared/${subject.name}
        - ${paths.root}/data/renders/${subject.name}/${item}
      params:
        - subject.name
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
        - ${paths.root}/reports/metrics/${subject.name}/${item}.frames.csv:
            cache: false
        - ${paths.root}/reports/metrics/${subject.name}/${item}.geometry.csv:
            cache: false
        # every split's scored frames in order, one row each (`frame` counts them): the plots below read them
        - ${paths.root}/reports/metrics/${subject.name}/${item}.train.csv:
            cache: false
        - ${paths.root}/reports/metrics/${subject.name}/${item}.test_pose.csv:
            cache: false
        - ${paths.root}/reports/metrics/${subject.name}/${item}.test_view.csv:
            cache: false
        - ${paths.root}/reports/metrics/${subject.name}/${item}.ood.csv:
            cache: false
      metrics:
        - ${paths.root}/reports/metrics/${subject.name}/${item}.json:
            cache: false

  report:
    cmd: smaga report --params params.yaml
    deps:
      - src/smaga/__init__.py
      - src/smaga/_lazy.py
      - src/smaga/errors.py
      - src/smaga/runtime.py
      - src/smaga/report
      - src/smaga/evaluate/__init__.py
      - src/smaga/evaluate/renders.py
      - src/smaga/render
      - src/smaga/io
      - src/smaga/paths.py
      - ${paths.root}/data/prepared/${subject.name}
      - ${paths.root}/data/renders/${subject.name}
      - ${paths.root}/reports/metrics/${subject.name}
      # PGI's figures and turntable, and the training curves (evaluate.methods' default, as in `plots:` below;
      # not the stage summaries, whose timings change when a stage reruns to the same outputs)
      - ${paths.root}/data/canonical/${subject.name}/gaussians.ply
      - ${paths.root}/data/canonical/${subject.name}/pgi_metrics.json
      - ${paths.root}/reports/stages/nerf4d/${subject.name}/dvclive/plots/metrics
      - ${paths.root}/reports/stages/smad/${subject.name}/dvclive/plots/metrics
      - ${paths.root}/reports/stages/smad_c0/${subject.name}/dvclive/plots/metrics
      - ${paths.root}/reports/stages/lbs/${subject.name}/dvclive/plots/metrics
    params:
      - subject.name
      - evaluate.methods
      - report
      - render
    outs:
      - ${paths.root}/reports/index.html:
          cache: false
    metrics:
      # a run's figures in one row of `dvc exp show` (`make exps`)
      - ${paths.root}/reports/headline.json:
          cache: false

# `dvc plots show` / `dvc plots diff`: the methods of `evaluate.methods`' default side by side (the training
# stages' own entries above add each loss curve of their DVCLive logs)
plots:
  - test_pose PSNR per scored frame:
      x: frame
      y:
        ${paths.root}/reports/metrics/${subject.name}/smad.test_pose.csv: psnr
        ${paths.root}/reports/metrics/${subject.name}/smad_c0.test_pose.csv: psnr
        ${paths.root}/reports/metrics/${subject.name}/lbs.test_pose.csv: psnr
  - test_pose motion error per scored frame:
      x: frame
      y:
        ${paths.root}/reports/metrics/${subject.name}/smad.test_pose.csv: motion_error
        ${paths.root}/reports/metrics/${subject.name}/smad_c0.test_pose.csv: motion_error
        ${paths.root}/reports/metrics/${subject.name}/lbs.test_pose.csv: motion_error
  - ood PSNR per scored frame:
      x: frame
      y:
        ${paths.root}/reports/metrics/${subject.name}/smad.ood.csv: psnr
        ${paths.root}/reports/metrics/${subject.name}/smad_c0.ood.csv: psnr
        ${paths.root}/reports/metrics/${subject.name}/lbs.ood.csv: psnr
  - photometric training loss:
      x: step
      y:
        ${paths.root}/reports/stages/nerf4d/${subject.name}/dvclive/plots/metrics/train/rgb.tsv: rgb
        ${paths.root}/reports/stages/smad/${subject.name}/dvclive/plots/metrics/train/rgb.tsv: rgb
        ${paths.root}/reports/stages/smad_c0/${subject.name}/dvclive/plots/metrics/train/rgb.tsv: rgb
        ${paths.root}/reports/stages/lbs/${subject.name}/dvclive/plots/metrics/train/l1.tsv: l1
