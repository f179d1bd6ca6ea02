# The pipeline. Each stage runs `smaga <verb> --params params.yaml` (params.yaml = conf/ composed by
# `make params`, or by `dvc exp run -S ...`), lists its own code as a dependency and only the params it reads.
stages:
  synth:
    cmd: smaga synth --params params.yaml
    deps:
      - src/smaga/synth
      - src/smaga/body
      - src/smaga/io
    params:
      - seed
      - subject
      - synth
    outs:
      - ${paths.root}/data/prepared/${subject.name}
