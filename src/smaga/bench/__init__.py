"""Benchmarks of smaga's hot kernels: time and memory on a fixed workload (`smaga bench render --json`).

The research probes that measure a trained model against the ground truth live in smaga.experiments.
"""
