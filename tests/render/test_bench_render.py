"""`smaga bench render --json` on a tiny cell: the fields exist and the two backends agree."""

from __future__ import annotations

import json

import pytest
import torch

from smaga.bench.cli import main
from smaga.errors import SmagaError


def test_bench_json_tiny(cpp_ext, capsys):
    main(["render", "--n", "300", "--sizes", "32", "--repeats", "2", "--torch-repeats", "1", "--threads", "2",
          "--device", "cpu", "--json"])  # fmt: skip
    cells = json.loads(capsys.readouterr().out)
    assert len(cells) == 1
    cell = cells[0]
    for key in ("backend", "median_ms", "ratio_cpp_over_torch", "max_abs_image_diff", "max_rel_grad_diff",
                "pixel_gaussian_pairs_per_s", "peak_rss_mb", "one_thread_median_ms", "speedup_vs_one_thread"):  # fmt: skip
        assert key in cell, key
    assert cell["backend"] == "cpp" and cell["n"] == 300 and cell["size"] == 32
    assert cell["device"] == "cpu" and cell["reference_backend"] == "torch" and cell["peak_device_mb"] == 0
    assert cell["max_rel_grad_diff"] < 1e-5 and cell["max_abs_image_diff"] < 1e-5
    assert cell["pixel_gaussian_pairs_per_s"] > 0 and cell["peak_rss_mb"] > 0


def test_bench_on_cuda_without_a_device_is_one_line(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)  # the refusal, on a machine with or without one
    with pytest.raises(SmagaError, match="--device cuda: this torch build sees no CUDA device") as err:
        main(["render", "--n", "300", "--sizes", "32", "--device", "cuda"])
    assert "\n" not in str(err.value)
