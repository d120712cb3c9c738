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

# The suite compiles some 150 programs and runs most of them for well under a second: it compiles them
# with compile_flags.SUITE (QUICK, as `wingbeat reproduce` does, and LLVM's optimisation off), and every
# process it starts inherits that
from wingbeat.compile_flags import SUITE, quick_compile  # noqa: E402

quick_compile(SUITE)

from wingbeat.params import load_params  # noqa: E402


@pytest.fixture(scope="session")
def params():
    """The default preset, mahjoubi2012."""
    return load_params()


def pytest_collection_modifyitems(config, items):
    """Tests that share a module-scoped fixture (a trimmed vehicle, a batch of flights, a designed
    controller) run on one xdist worker, so it is computed once per run, not once per worker
    (``make test`` runs ``--dist loadgroup``, which hands out those groups first, the largest first,
    then the other tests one at a time).  Of those, the examples go first: they are the longest, and
    what they compile (a 6 s flight, for one) is then in the shared cache for the tests after them."""
    for item in items:
        defs = getattr(item, "_fixtureinfo", None)
        shared = defs is not None and any(
            d.scope == "module" for fixturedefs in defs.name2fixturedefs.values() for d in fixturedefs)
        if shared:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
    items.sort(key=lambda item: item.module.__name__ != "test_examples")  # stable: otherwise in file order
