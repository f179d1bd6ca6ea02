# @package _global_
# 2-core CPU, 256x256: what `make run` uses.
profile:
  name: default
