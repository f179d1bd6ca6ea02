"""`threads: 0` (the default) follows the CPUs the job may use; an explicit count wins; a negative one fails."""

from __future__ import annotations

import pytest
import torch

from smaga.config import ConfigError, compose, to_yaml
from smaga.errors import SmagaError
from smaga.runtime import SLURM_CPUS, configure_torch, resolve_threads


@pytest.fixture()
def mask(monkeypatch):
    """Pretend the process may run on `n` CPUs (what taskset or a SLURM cgroup would give it)."""
    monkeypatch.delenv(SLURM_CPUS, raising=False)

    def set_mask(n: int) -> None:
        monkeypatch.setattr("os.sched_getaffinity", lambda pid: set(range(100, 100 + n)))

    return set_mask


@pytest.mark.parametrize("n", [1, 3, 8])
def test_auto_follows_the_affinity_mask(mask, n):
    mask(n)
    assert resolve_threads(0) == n


def test_slurm_cpus_per_task_takes_precedence(mask, monkeypatch):
    mask(16)
    monkeypatch.setenv(SLURM_CPUS, "5")
    assert resolve_threads(0) == 5


def test_an_explicit_count_wins(mask, monkeypatch):
    mask(16)
    monkeypatch.setenv(SLURM_CPUS, "5")
    assert resolve_threads(3) == 3


def test_a_bad_slurm_value_is_one_line_naming_it(mask, monkeypatch):
    monkeypatch.setenv(SLURM_CPUS, "four")
    with pytest.raises(SmagaError, match=SLURM_CPUS) as err:
        resolve_threads(0)
    assert "\n" not in str(err.value)


def test_a_negative_count_is_one_line():
    with pytest.raises(SmagaError, match="threads: -2 < 0") as err:
        resolve_threads(-2)
    assert "\n" not in str(err.value)


def test_configure_torch_sets_the_resolved_count(mask):
    before = torch.get_num_threads()
    try:
        mask(3)
        configure_torch(0, "cpu")
        assert torch.get_num_threads() == 3
        configure_torch(1, "cpu")
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)


def test_the_default_is_auto_and_params_keep_the_literal(mask):
    mask(7)
    cfg = compose([])
    assert cfg.threads == 0 and "\nthreads: 0\n" in to_yaml(cfg)  # params.yaml: the same on every machine
    assert compose(["threads=4"]).threads == 4
    with pytest.raises(ConfigError, match="threads"):
        compose(["threads=-1"])
    with pytest.raises(ConfigError, match="threads"):
        compose(["threads=two"])  # typed: not an int
