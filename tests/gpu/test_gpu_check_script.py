"""scripts/gpu_check.sh cannot run without a GPU; here: it parses, and what it calls exists and accepts its flags."""

from __future__ import annotations

import re
import shlex
import subprocess

import pytest

from smaga.bench.cli import _parser
from tests.helpers import REPO

SCRIPT = REPO / "scripts" / "gpu_check.sh"


def test_the_script_parses():
    proc = subprocess.run(["bash", "-n", str(SCRIPT)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_every_test_file_it_runs_exists_and_is_gpu_marked():
    named = set(re.findall(r"tests/gpu/\S+\.py", SCRIPT.read_text()))
    assert len(named) == 2
    for rel in named:
        assert (REPO / rel).is_file(), rel
        assert "pytestmark = CUDA_ONLY" in (REPO / rel).read_text(), rel


def test_the_make_target_it_runs_exists():
    proc = subprocess.run(["make", "-n", "setup-cuda"], cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 0 and "'.[dev,cuda]'" in proc.stdout, proc.stdout + proc.stderr


@pytest.mark.parametrize("device", ["cuda", "cpu"])
def test_the_bench_accepts_its_flags(device):
    line = re.search(r"smaga bench render (--device .*?) --json", SCRIPT.read_text(), re.S).group(1)
    args = shlex.split(line.replace("\\\n", " ").replace("$device", device).replace("\\$(nproc)", "4"))
    parsed = _parser().parse_args(["render", *args])
    assert parsed.device == device and parsed.n == [10000, 40000] and parsed.threads == 4
