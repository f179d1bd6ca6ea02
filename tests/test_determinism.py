"""A seeded run repeats to the bit on CPU with several threads (`smaga.runtime.configure_torch`)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from smaga.cli import run_stage
from smaga.config import compose
from smaga.runtime import configure_torch

from .lbs.conftest import make_ball_root


@pytest.fixture
def torch_state():
    """Restore the process-wide thread count and deterministic flag after the test."""
    threads, flag = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
    fill = torch.utils.deterministic.fill_uninitialized_memory
    yield
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(flag)
    torch.utils.deterministic.fill_uninitialized_memory = fill


def _gather_grad(table: torch.Tensor, idx: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    p = table.clone().requires_grad_()
    (w * p[idx]).pow(2).sum().backward()
    return p.grad


def test_gather_backward_repeats_with_two_threads(torch_state):
    # the op that moved the LBS baseline: rows of a table gathered by unsorted, repeated indices (its skinning
    # field's voxel corners); without deterministic kernels two threads add the duplicates in varying order
    configure_torch(2, "cpu")
    assert torch.get_num_threads() == 2 and torch.are_deterministic_algorithms_enabled()
    assert not torch.utils.deterministic.fill_uninitialized_memory  # a debugging aid that only costs time
    g = torch.Generator().manual_seed(0)
    table = torch.randn(40_000, 31, generator=g)
    idx = torch.randint(0, 40_000, (200_000,), generator=g)
    w = torch.rand(200_000, 1, generator=g)
    first = _gather_grad(table, idx, w)
    for _ in range(5):
        assert torch.equal(_gather_grad(table, idx, w), first)


def test_lbs_stage_repeats_with_two_threads(ball_subject: Path, tmp_path: Path, torch_state):
    # a whole two-thread stage run repeats (frame order, densification, checkpoint); the ball's gathers are too
    # small to show the thread-order sums, which the test above catches
    overrides = ["profile=tiny", "subject.name=ball", "threads=2", "lbs.train.iterations=40",
                 "lbs.train.log_every=1", "lbs.render_splits=[train]"]
    runs = []
    for k in range(2):
        root = make_ball_root(ball_subject, tmp_path / f"run{k}")
        run_stage("train-lbs", compose([*overrides, f"paths.root={root}"]))
        summary = json.loads((root / "reports" / "stages" / "lbs" / "ball" / "summary.json").read_bytes())
        runs.append((summary["l1_history"], torch.load(root / "models" / "lbs" / "ball" / "checkpoint.pt",
                                                      weights_only=True)["model"]))
    (h0, m0), (h1, m1) = runs
    assert h0 == h1
    for key in m0:
        torch.testing.assert_close(m0[key], m1[key], rtol=0, atol=0, msg=key)
