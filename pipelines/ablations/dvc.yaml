# The ablation study (`make ablations`; docs/ablations.md), kept out of the root dvc.yaml so that `dvc repro`
# (`make run`) builds only the main pipeline. One cached stage per row (a dict foreach gives named rows:
# ablate@A0, ...): each declares only its own row's params plus the shared keys that row reads, so editing
# ablations.rows.B2 reruns ablate@B2 (and the tables) and nothing else. Paths are relative to the repo root.
vars:
  - ../../params.yaml
stages:
  ablate:
    foreach: ${ablations.rows}
    do:
      wdir: ../..
      cmd: smaga ablate --params params.yaml ablations.row=${key}
      deps:
        - src/smaga/__init__.py
        - src/smaga/_lazy.py
        - src/smaga/errors.py
        - src/smaga/runtime.py
        - src/smaga/paths.py
        - src/smaga/ablations/__init__.py
        - src/smaga/ablations/rows.py
        - src/smaga/ablations/stage.py
        - src/smaga/graph
        - src/smaga/smad
        - src/smaga/evaluate
        - src/smaga/scene
        - src/smaga/render
        - src/smaga/body
        - src/smaga/io
        - ${paths.root}/data/prepared/${subject.name}
        - ${paths.root}/data/canonical/${subject.name}/gaussians.ply
      params:
        - ablations.rows.${key}
        - ablations.budget
        - seed
        - device
        - threads
        - subject
        - graph
        - smad
        - evaluate
        - render
      outs:
        - ${paths.root}/data/ablations/${subject.name}/${key}
      # outside the row's folder: DVC refuses a metrics file inside another output
      metrics:
        - ${paths.root}/reports/ablation-metrics/${subject.name}/${key}.json:
            cache: false
  ablation-tables:
    wdir: ../..
    cmd: smaga ablation-tables --params params.yaml
    deps:
      - src/smaga/__init__.py
      - src/smaga/_lazy.py
      - src/smaga/errors.py
      - src/smaga/runtime.py
      - src/smaga/paths.py
      - src/smaga/ablations
      - src/smaga/report/__init__.py
      - src/smaga/report/media.py
      - src/smaga/report/paper.py
      - src/smaga/io
      - ${paths.root}/data/ablations/${subject.name}
    params:
      - ablations
      - subject.name
      - graph.n_nodes
      - evaluate.splits
    outs:
      - ${paths.root}/reports/ablations
    metrics:
      - ${paths.root}/reports/ablation-metrics/${subject.name}/verdicts.json:
          cache: false
