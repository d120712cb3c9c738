import atexit
import os
import shutil
import tempfile

import pytest

# Every test run gets its own empty cache folder (trims, compiled executables): tests never read or
# fill the user's cache, and each run starts cold.  The pytest-xdist workers inherit the folder from
# the process that starts them and share it, as a study's Dask workers do: what one worker compiled
# (a trim, a flight), the other and every example's process read.  WINGBEAT_CACHE_DIR=off, set before
# pytest starts, keeps the caches off (tools/mutants.py: a mutant must reuse no trim or compile).
if os.environ.get("WINGBEAT_CACHE_DIR") != "off":
    if "WINGBEAT_TEST_CACHE_DIR" not in os.environ:  # the first pytest process of this run: it removes it at the end
        os.environ["WINGBEAT_TEST_CACHE_DIR"] = tempfile.mkdtemp(prefix="wingbeat-test-cache-")
        atexit.register(shutil.rmtree, os.environ["WINGBEAT_TEST_CACHE_DIR"], ignore_errors=True)
    os.environ["WINGBEAT_CACHE_DIR"] = os.environ["WINGBEAT_TEST_CACHE_DIR"]

from wingbeat.params import load_params  # noqa: E402


@pytest.fixture(scope="session")
def params():
    """The default preset, mahjoubi2012."""
    return load_params()
