"""`wingbeat reproduce --jobs N`: the report's parts computed in worker processes land where one process puts them, and the workers end with it."""

import os
import signal
import subprocess
import sys
import time
from functools import partial

import pytest

from wingbeat.report import reproduce


def _part(names, out, log):
    """A stand-in for one of the report's parts: its names, and the process that computed it."""
    texts = tuple(f"<{name} from {os.getpid()}>" for name in names)
    return texts if len(names) > 1 else texts[0]


def test_parts_from_worker_processes_fill_the_report_as_in_one(tmp_path, monkeypatch):
    parts = tuple((name, partial(_part, name if isinstance(name, tuple) else (name,))) for name, _ in reproduce.PARTS)
    monkeypatch.setattr(reproduce, "PARTS", parts)
    one, two = (reproduce.run(tmp_path / str(jobs), log=lambda m: None, jobs=jobs).read_text() for jobs in (1, 2))
    here = f" from {os.getpid()}>"
    sections = ["table", "profile", "loo", "flights", "noise", "sensitivity", "authority", "moving_air", "ti_sc", "model_form", "physical"]
    assert two.count(here) == 0 and one.count(here) == len(sections)  # computed elsewhere, and every part was
    strip = lambda text: [line.split(" from ")[0] for line in text.splitlines() if line.startswith("<")]  # noqa: E731
    assert strip(one) == strip(two) == [f"<{name}" for name in sections]  # each in its place, in the report's order


KILLED = """
import os, sys, time
from functools import partial
from pathlib import Path
from wingbeat.report import reproduce

def wait(names, out, log):  # a part that takes long: the worker says it started, then computes on
    (Path(sys.argv[1]) / f"worker-{os.getpid()}").touch()
    time.sleep(120)

if __name__ == "__main__":
    reproduce.PARTS = tuple((name, partial(wait, name)) for name, _ in reproduce.PARTS)
    reproduce.run(Path(sys.argv[1]) / "out", log=lambda m: None, jobs=2)
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has ended
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc to see the workers")
def test_workers_end_when_the_reproduce_process_is_killed(tmp_path):
    """SIGTERM reaches only the parent (Ctrl-C reaches the process group): its workers must not go on."""
    (tmp_path / "killed.py").write_text(KILLED)
    parent = subprocess.Popen([sys.executable, str(tmp_path / "killed.py"), str(tmp_path)])
    deadline = time.monotonic() + 120
    while len(list(tmp_path.glob("worker-*"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    workers = [int(p.name.split("-")[1]) for p in tmp_path.glob("worker-*")]
    assert len(workers) == 2, "the workers did not start"
    parent.send_signal(signal.SIGTERM)
    parent.wait(timeout=30)
    deadline = time.monotonic() + 10
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(_alive(w) for w in workers)
