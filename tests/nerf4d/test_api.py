"""The public APIs of smaga.nerf4d and smaga.distill: every name of `__all__` resolves, lazily (importing the
packages, as smaga.config does for their schemas, imports no torch)."""

import subprocess
import sys

import pytest


@pytest.mark.parametrize("package", ["smaga.nerf4d", "smaga.distill"])
def test_every_public_name_resolves(package):
    mod = __import__(package, fromlist=["__all__"])
    for name in mod.__all__:
        assert getattr(mod, name) is not None, name
    with pytest.raises(AttributeError, match="has no attribute 'nope'"):
        getattr(mod, "nope")


def test_the_packages_import_without_torch_and_train_stays_the_function():
    code = ("import sys, smaga.config, smaga.nerf4d, smaga.distill\n"
            "assert 'torch' not in sys.modules, 'torch imported'\n"
            "import smaga.nerf4d.training\n"
            "from smaga.nerf4d import train\n"
            "assert callable(train) and train.__module__ == 'smaga.nerf4d.training'\n")
    subprocess.run([sys.executable, "-c", code], check=True)
