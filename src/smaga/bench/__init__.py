"""Micro-benchmarks of the hot kernels (`smaga bench render --json`)."""
