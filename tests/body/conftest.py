import pytest

from smaga.body import load_body


@pytest.fixture(scope="package")
def body():
    """The default-phenotype cmu_mb body (anny builds in ~1 s with a warm cache)."""
    return load_body({})
