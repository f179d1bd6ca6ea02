# @package _global_
# 2-core CPU, 128x128: what `make run` uses.
profile:
  name: default
