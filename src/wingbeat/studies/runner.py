"""Running a study's pieces (chunks, or sensitivity variants) in this process or on Dask, and
stopping within seconds on Ctrl-C (:class:`Interrupted`).  Shared by wingbeat.studies.study and
wingbeat.studies.sensitivity."""

from __future__ import annotations

import contextlib
import logging
import signal
import threading

from ..errors import InputError
from ..results import ctrl_c_held


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a study (or a sensitivity run): ``safe`` of its ``total`` chunks are on disk."""

    def __init__(self, safe: int, total: int):
        super().__init__(f"interrupted: {safe} of {total} chunks are safe")
        self.safe, self.total = safe, total


@contextlib.contextmanager
def _latched_sigint():
    """Ctrl-C raises KeyboardInterrupt as usual, and is remembered (the event yielded): the work still
    stops if a library swallows the exception (Python drops one raised inside a ``__del__``).  A handler
    someone else set (an interactive shell's) is kept, and called after the event is set."""
    hit = threading.Event()
    main = threading.current_thread() is threading.main_thread()  # signals reach only the main thread
    previous = signal.getsignal(signal.SIGINT) if main else None

    def handler(signum, frame):
        hit.set()
        if previous is not signal.default_int_handler:
            return previous(signum, frame)
        raise KeyboardInterrupt

    ours = main and callable(previous)  # not SIG_IGN, SIG_DFL or None (a handler not set from Python): left alone
    if ours:
        signal.signal(signal.SIGINT, handler)
    try:
        yield hit
    finally:
        if ours:
            signal.signal(signal.SIGINT, previous)


# Run in each local worker process: Ctrl-C at a terminal reaches the whole process group, and the
# study's own process stops the workers; a worker that died of it would print a traceback and restart.
_WORKERS_IGNORE_SIGINT = "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\n"


def _client(workers: int | None, scheduler: str | None):
    """A Dask client (and the LocalCluster it runs on, or None).  Not the default scheduler of this
    process: with one, xarray guards every file this process writes with a cluster-wide
    ``distributed.Lock``, a round trip to the scheduler that a Ctrl-C can leave held (a hang)."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="5s", set_as_default=False), None
        except Exception as exc:  # refused, timed out, not a scheduler (garbage handshake): all the address's fault
            raise InputError(f"--scheduler: cannot reach a Dask scheduler at {scheduler!r} ({type(exc).__name__})") from None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           # no dashboard; the scheduler's own HTTP server on a free port, not 8787: a second
                           # study on the machine would otherwise warn that the port is taken
                           scheduler_kwargs={"dashboard_address": ":0"},
                           preload=[_WORKERS_IGNORE_SIGINT],
                           # the workers' own logs off: a chunk that fails raises here, from its future, and a
                           # worker stopped mid-chunk by Ctrl-C would print warnings, or an error with a
                           # traceback when its heartbeat finds the scheduler already closed
                           silence_logs=logging.CRITICAL)
    return Client(cluster, set_as_default=False), cluster


def _close(client, cluster, futures, abandon: bool) -> None:
    """Close the client and the local cluster; with ``abandon``, cancel the work first, without the
    warnings that workers stopped mid-chunk bring (their nannies kill them after a few seconds)."""
    logger = logging.getLogger("distributed")
    level = logger.level
    if abandon:
        logger.setLevel(logging.CRITICAL)
    try:
        if abandon:
            client.cancel(list(futures), force=True)
        client.close()
        if cluster is not None:
            cluster.close()
    finally:
        logger.setLevel(level)


def run_pieces(work, config_json: str, todo: list[int], client, cluster, on_done) -> None:
    """``on_done(i, work(config_json, i))`` for each piece i in ``todo``: here, in order, or on the Dask
    ``client`` as they finish (retried if a worker dies).  Closes the client and cluster at the end.
    Ctrl-C: KeyboardInterrupt, within seconds (the cluster closed first)."""
    with _latched_sigint() as interrupted:
        if client is None:
            for i in todo:
                result = work(config_json, i)
                with ctrl_c_held():  # a piece is written and counted whole
                    on_done(i, result)
                if interrupted.is_set():
                    raise KeyboardInterrupt
            return
        from distributed import as_completed

        futures = {}
        try:
            futures = {client.submit(work, config_json, i, retries=3, pure=False): i for i in todo}
            for future in as_completed(futures, loop=client.loop):
                result = future.result()
                with ctrl_c_held():
                    on_done(futures[future], result)
                if interrupted.is_set():
                    raise KeyboardInterrupt
        except BaseException:  # Ctrl-C, or a piece that failed: the rest is dropped
            with contextlib.suppress(KeyboardInterrupt):  # a second Ctrl-C while closing: it is quick anyway
                _close(client, cluster, futures, abandon=True)
            raise
        _close(client, cluster, futures, abandon=False)
        if interrupted.is_set():  # a Ctrl-C whose exception the closing swallowed: still an interruption
            raise KeyboardInterrupt
