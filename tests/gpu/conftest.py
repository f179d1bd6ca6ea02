"""Tests that need a CUDA device: marked `gpu` (`pytest -m gpu`; scripts/gpu_check.sh) and skipped elsewhere."""

from __future__ import annotations

import pytest
import torch

NO_CUDA = "no CUDA device (torch.cuda.is_available() is False)"

# every module here starts with `pytestmark = CUDA_ONLY`
CUDA_ONLY = [pytest.mark.gpu, pytest.mark.skipif(not torch.cuda.is_available(), reason=NO_CUDA)]
