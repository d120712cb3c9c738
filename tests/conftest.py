import pytest

from wingbeat.params import load_params


@pytest.fixture(scope="session")
def params():
    """The default preset, mahjoubi2012."""
    return load_params()
