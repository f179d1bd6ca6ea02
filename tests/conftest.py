"""Shared fixtures: a tiny analytic prepared subject (a moving ball seen by two cameras), one torch thread.

The helpers they use, and those tests import across directories, live in tests/helpers/.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers import make_ball_subject


@pytest.fixture(scope="package")
def ball_subject(tmp_path_factory) -> Path:
    """A tiny analytic prepared subject (read-only: copy it before modifying)."""
    return make_ball_subject(tmp_path_factory.mktemp("prepared"))


@pytest.fixture(scope="package")
def follow_ball_subject(tmp_path_factory) -> Path:
    """The ball subject with a training camera that zooms and follows the ball (intrinsics per frame)."""
    return make_ball_subject(tmp_path_factory.mktemp("prepared"), follow=True)


@pytest.fixture()
def one_thread():
    """One torch intra-op thread for tiny tensors (thread hand-off would dominate, and thrash under load)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
