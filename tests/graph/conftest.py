"""SMAD tests run tiny tensors: one intra-op thread avoids thread hand-off dominating (and thrashing under load)."""

from __future__ import annotations

import pytest
import torch


@pytest.fixture(autouse=True)
def _one_thread():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
