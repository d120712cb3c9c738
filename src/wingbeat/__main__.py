"""``python -m wingbeat`` and the ``wingbeat`` console script."""

import sys

from .cli import main


def run() -> None:
    _exit_now(main())


def _exit_now(code: int) -> None:
    """Exit without the interpreter's teardown.

    Freeing JAX's compiled programs and every loaded module takes 0.3-0.5 s after a command that used
    JAX (measured with ``bench/run.py --processes``), a sixth of a warm ``wingbeat fly``.  What a
    normal exit does that matters is done first: other threads joined, the ``atexit`` handlers run
    (logging, Dask, multiprocessing), stdout and stderr flushed.  Every result file is already closed:
    they are written atomically (``wingbeat.results``)."""
    import atexit
    import os
    import threading

    # What interpreter shutdown calls, in its order.  threading._shutdown first runs the hooks that
    # let idle ThreadPoolExecutor workers (dask's, for one) end, then joins the other threads:
    # joining those workers without the hooks waits forever.
    threading._shutdown()  # noqa: SLF001
    atexit._run_exitfuncs()  # noqa: SLF001
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (`wingbeat ... | head`) or stream
            pass
    os._exit(code)


if __name__ == "__main__":
    run()
