"""Worker processes: how many a command may start, starting them, and making them die with their parent.

Every process pool and worker process of :mod:`analysis` (the batch pools
of ``score``, ``screen``, ``sensitivity``, ``study show``, ``report``, and
the study workers of ``optimize``) follows three rules:

- **A bound on the count.** :func:`max_workers` is
  :data:`MAX_WORKERS_PER_CORE` processes per core of this machine: more than
  that only compete for the cores (every task is CPU-bound) while each holds
  its own interpreter, NumPy and model cache (about 100 MB), so a typo such as
  ``--workers 1000000`` is refused by :func:`analysis._util.check_workers`
  before a process starts.
- **A failed start is one error.** When the system refuses a new process
  (``fork``: "Resource temporarily unavailable" under a process limit,
  ``ulimit -u``, or out of memory), the processes already started are
  killed and :class:`WorkerStartError` says how many started and why
  (:func:`start_failed`); nothing is left waiting for work that never comes.
- **Workers die with their parent.** :func:`watch_parent`, run first in each
  worker (:func:`pool_initializer` for pools), asks Linux to send SIGKILL
  when the parent dies (``PR_SET_PDEATHSIG``) and watches the parent's pipe
  and ``os.getppid()`` as a fallback, so ``kill -9`` or ``kill -TERM`` of
  ``crawlergrip score`` leaves no worker running.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Iterable
from typing import Any

from tendon_model.errors import CrawlergripError

__all__ = [
    "MAX_WORKERS_PER_CORE",
    "WorkerStartError",
    "cores",
    "max_workers",
    "set_parent_death_signal",
    "watch_parent",
    "pool_initializer",
    "kill_processes",
    "start_failed",
]

#: Worker processes allowed per core (see the module notes).
MAX_WORKERS_PER_CORE: int = 4


class WorkerStartError(CrawlergripError):
    """The system refused to start a worker process (a process limit, no memory)."""


def cores() -> int:
    """Cores this process may run on (its CPU affinity; at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def max_workers() -> int:
    """The most worker processes a command may start: :data:`MAX_WORKERS_PER_CORE` per core."""
    return MAX_WORKERS_PER_CORE * cores()


def set_parent_death_signal() -> None:
    """Linux: have the kernel send SIGKILL to this process when its parent dies (best effort)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        pass


def watch_parent(interval: float = 0.5) -> threading.Thread | None:
    """In a worker process: exit at once when the parent process is gone.

    Parameters
    ----------
    interval : float
        Seconds between the fallback ``os.getppid()`` checks, s.

    Returns
    -------
    threading.Thread or None
        The daemon thread that watches, or None outside a multiprocessing child.
    """
    from multiprocessing.connection import wait

    parent = multiprocessing.parent_process()
    if parent is None:
        return None
    parent_pid = parent.pid
    set_parent_death_signal()
    if os.getppid() != parent_pid:  # the parent died before we got here
        os._exit(1)
    sentinel = getattr(parent, "sentinel", None)

    def run() -> None:
        while True:
            if sentinel is not None:
                try:
                    if wait([sentinel], timeout=interval):  # the parent's end of the pipe closed
                        os._exit(1)
                except (OSError, ValueError):
                    time.sleep(interval)
            else:
                time.sleep(interval)
            if os.getppid() != parent_pid:
                os._exit(1)

    t = threading.Thread(target=run, name="crawlergrip-parent-watch", daemon=True)
    t.start()
    return t


def pool_initializer() -> None:
    """Initializer of a pool's worker: leave Ctrl-C to the parent, and die with the parent."""
    # The parent cancels cleanly on Ctrl-C and keeps finished rows; its workers ignore it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    watch_parent()


def kill_processes(procs: Iterable[Any]) -> None:
    """SIGKILL and reap ``multiprocessing`` processes (those not started or already gone are skipped)."""
    procs = [p for p in procs if getattr(p, "pid", None) is not None]
    for p in procs:
        try:
            p.kill()
        except (OSError, ValueError, AttributeError):
            pass
    for p in procs:
        try:
            p.join(timeout=5)
        except (OSError, ValueError, AssertionError, AttributeError):
            pass


def start_failed(error: OSError, started: int, wanted: int, procs: Iterable[Any] = ()) -> WorkerStartError:
    """Kill the processes already started and return the one-line error for a refused start.

    Parameters
    ----------
    error : OSError
        What ``fork``/``spawn`` raised.
    started : int
        Processes that did start.
    wanted : int
        Processes asked for.
    procs : iterable of multiprocessing.Process
        The started processes, killed here.
    """
    kill_processes(procs)
    why = error.strerror or str(error) or type(error).__name__
    return WorkerStartError(
        f"could not start worker process {started + 1} of {wanted}: {why} (the system's limit "
        "of processes for this user, ulimit -u, or its memory); give fewer --workers"
    )
