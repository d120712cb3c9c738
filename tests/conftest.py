import os
import tempfile

import pytest

# Every test process gets its own empty cache folder (trims, compiled executables): tests never
# read or fill the user's cache, and each run starts cold.
os.environ["WINGBEAT_CACHE_DIR"] = tempfile.mkdtemp(prefix="wingbeat-test-cache-")

from wingbeat.params import load_params  # noqa: E402


@pytest.fixture(scope="session")
def params():
    """The default preset, mahjoubi2012."""
    return load_params()
