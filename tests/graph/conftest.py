"""Graph tests run tiny tensors on one torch thread (tests/conftest.py: one_thread)."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _one_thread(one_thread):
    yield
