"""A study's workers: their sampler and shared budget, lost trials, processes that die with their parent.

:func:`run_workers` runs the worker jobs of :func:`analysis.study.optimize`:
in this process for one worker, else one "spawn" process each. The rules:

- **The budget is shared.** :func:`budget_count` counts the budgeted trials
  of the study (complete, pruned, running, and failed with an ``error``); a
  worker stops when they reach the budget, and a trial that starts although
  the budget is taken (a race between workers) is closed at once as FAIL
  with the user attribute ``surplus``, never evaluated.
- **A worker dies with the process that started it.** Each watches its
  parent (:func:`watch_parent`: the parent's sentinel pipe, with a
  ``getppid`` check as a fallback, and on Linux ``PR_SET_PDEATHSIG``) and
  exits at once when the parent is gone, e.g. after ``kill -9`` of
  ``crawlergrip optimize``. Its running trial is then lost like any other and
  failed by the next rule.
- **Lost local trials are failed whenever a trial starts.** Before a worker
  starts a trial (and before it decides the budget is spent) it marks FAIL
  (attribute ``lost``) every RUNNING trial of this host whose process no
  longer exists (:func:`fail_lost_local_trials`), so a killed neighbour's
  trial does not hold the budget until a later restart; on start,
  :func:`fail_stale_trials` does the same and runs Optuna's heartbeat check.
- **A surplus trial is one log line.** Optuna would log it as a failed trial
  with a traceback; :func:`quiet_surplus_logs` rewrites that record into one
  line and drops the follow-up line.
"""

from __future__ import annotations

import logging
import math
import multiprocessing
import os
import re
import socket
import sys
import time
import warnings
import zlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from datetime import datetime
from typing import Any

import numpy as np

from tendon_model.errors import CrawlergripError, UnknownKeyError

from .._procs import start_failed, watch_parent
from .._util import redact_url
from ._storage import StudyError, default_storage, resolve_storage

__all__ = [
    "SAMPLERS",
    "make_sampler",
    "budget_count",
    "fail_stale_trials",
    "fail_lost_trial",
    "fail_lost_local_trials",
    "pid_is_running",
    "watch_parent",
    "quiet_surplus_logs",
    "join_all",
    "run_workers",
    "run_worker",
    "WorkerJob",
    "SurplusTrial",
]

#: Samplers by name.
SAMPLERS: tuple[str, ...] = ("tpe", "cmaes", "random", "nsga2")
#: The user attribute of a trial failed by an error of its design (such a trial is budgeted).
BUDGET_FAIL_ATTR = "error"


def make_sampler(name: str = "tpe", seed: int | None = 0, n_startup_trials: int = 10) -> Any:
    """An Optuna sampler by name, seeded.

    Parameters
    ----------
    name : {"tpe", "cmaes", "random", "nsga2"}
        ``tpe``: Optuna's default TPE (the paper's choice) with
        ``constant_liar=True`` so that parallel workers avoid each other's
        running points (single- and multi-objective); ``cmaes``: CMA-ES (needs
        the ``cmaes`` package), started from the box centre; ``random``: uniform
        (the unbiased record for parameter-effect statistics); ``nsga2``:
        Optuna's ``NSGAIISampler`` (multi-objective, generations of 50).
    seed : int, optional
        Sampler seed.
    n_startup_trials : int
        Random trials before TPE / CMA-ES take over.
    """
    import optuna

    if name == "tpe":
        with warnings.catch_warnings():  # constant_liar is experimental before Optuna 4.4; it is wanted here
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return optuna.samplers.TPESampler(
                seed=seed, constant_liar=True, n_startup_trials=n_startup_trials
            )
    if name == "cmaes":
        try:
            import cmaes  # noqa: F401
        except ImportError:
            raise StudyError("sampler 'cmaes' needs the package 'cmaes' (pip install cmaes)") from None
        return optuna.samplers.CmaEsSampler(
            seed=seed, n_startup_trials=n_startup_trials, warn_independent_sampling=False
        )
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed)
    raise UnknownKeyError("sampler", name, SAMPLERS)


class SurplusTrial(Exception):
    """A trial started after the budget was taken; it is closed without evaluation."""


def budget_count(trials: Iterable[Any]) -> int:
    """Number of budgeted trials: complete, pruned, running, and failed with an ``error`` attribute.

    Parameters
    ----------
    trials : iterable of optuna.trial.FrozenTrial
        The study's trials.
    """
    from optuna.trial import TrialState

    n = 0
    for t in trials:
        if t.state in (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING):
            n += 1
        elif t.state == TrialState.FAIL and BUDGET_FAIL_ATTR in t.user_attrs:
            n += 1
    return n


def fail_stale_trials(study: Any, stale_after: float | None = None) -> list[int]:
    """Mark lost trials FAIL; returns their numbers.

    A RUNNING trial is lost when its worker (host and pid in the trial's
    ``worker`` attribute) is this host and no longer runs, or when it started
    more than ``stale_after`` seconds ago. Optuna's heartbeat check runs too
    (RDB storages with a heartbeat).

    Parameters
    ----------
    study : optuna.Study
        The study.
    stale_after : float, optional
        Age, s, after which any RUNNING trial counts as lost (for workers on
        other hosts of a journal file); ``None``: never by age alone.
    """
    import optuna
    from optuna.trial import TrialState

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)
    host = socket.gethostname()
    now = datetime.now()
    failed = []
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        lost = _worker_gone(t, host)
        if not lost and stale_after is not None and t.datetime_start is not None:
            lost = (now - t.datetime_start).total_seconds() > stale_after
        if not lost:
            continue
        if fail_lost_trial(study, t, "worker gone; failed on resume"):
            failed.append(t.number)
    return failed


def fail_lost_trial(study: Any, trial: Any, why: str) -> bool:
    """Mark a RUNNING trial whose worker is gone as FAIL, noting ``why`` in its ``lost`` attribute.

    Returns False when another process closed the trial first.
    """
    from optuna.trial import TrialState

    try:
        study._storage.set_trial_user_attr(trial._trial_id, "lost", why)
        study._storage.set_trial_state_values(trial._trial_id, state=TrialState.FAIL)
    except Exception:  # another process closed it first
        return False
    return True


def _worker_gone(trial: Any, host: str) -> bool:
    """Whether the trial's worker (its ``worker`` attribute) ran on ``host`` and its process is gone."""
    w = trial.user_attrs.get("worker") or {}
    pid = w.get("pid")
    return w.get("host") == host and isinstance(pid, int) and pid != os.getpid() and not pid_is_running(pid)


#: Name of the Optuna logger that reports failed trials.
_OPTUNA_OPTIMIZE_LOGGER = "optuna.study._optimize"


def pid_is_running(pid: int) -> bool:
    """Whether process ``pid`` on this host exists and is not a zombie (an exited, unreaped child).

    Parameters
    ----------
    pid : int
        Process id.
    """
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return False
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            stat = f.read()
    except OSError:  # no /proc (not Linux) or it just went away
        return True
    state = stat[stat.rfind(b")") + 2 : stat.rfind(b")") + 3]
    return state not in (b"Z", b"X")


def fail_lost_local_trials(study: Any, trials: list | None = None) -> list[int]:
    """Mark FAIL every RUNNING trial of this host whose worker process no longer exists.

    Parameters
    ----------
    study : optuna.Study
        The study.
    trials : list of optuna.trial.FrozenTrial, optional
        The study's trials when the caller has them already.

    Returns
    -------
    list of int
        Numbers of the trials failed now (attribute ``lost`` set).
    """
    from optuna.trial import TrialState

    host = socket.gethostname()
    if trials is None:
        trials = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    failed = []
    for t in trials:
        if (
            t.state == TrialState.RUNNING
            and _worker_gone(t, host)
            and fail_lost_trial(study, t, "worker gone; failed by a running worker")
        ):
            failed.append(t.number)
    return failed


_SURPLUS_RE = re.compile(
    r"^Trial (\d+) failed with parameters: .*because of the following error: SurplusTrial\((.*)\)\.?$", re.S
)
_VALUE_RE = re.compile(r"^Trial (\d+) failed with value None\.$")
_INTERRUPT_RE = re.compile(
    r"^Trial (\d+) failed with parameters: .*because of the following error: KeyboardInterrupt\(.*\)\.?$",
    re.S,
)


class _SurplusFilter(logging.Filter):
    """Turns Optuna's two-record, traceback-carrying report of a surplus trial into one line."""

    def __init__(self) -> None:
        super().__init__("crawlergrip-surplus")
        self.numbers: set[int] = set()

    def filter(self, record: logging.LogRecord) -> bool:
        msg = record.getMessage()
        m = _SURPLUS_RE.match(msg)
        if m:
            n = int(m.group(1))
            self.numbers.add(n)
            record.msg = f"Trial {n} closed unevaluated: the study's budget was already taken (surplus)"
            record.args = ()
            record.exc_info = None
            record.exc_text = None
            return True
        m = _INTERRUPT_RE.match(msg)
        if m:  # Ctrl-C: one line per trial in flight, not Optuna's traceback
            n = int(m.group(1))
            self.numbers.add(n)
            record.msg = f"Trial {n} interrupted (Ctrl-C): failed, not counted in the budget"
            record.args = ()
            record.exc_info = None
            record.exc_text = None
            return True
        m = _VALUE_RE.match(msg)
        if m and int(m.group(1)) in self.numbers:
            self.numbers.discard(int(m.group(1)))
            return False
        return True


def quiet_surplus_logs() -> None:
    """Install (once per process) the filter that makes each surplus trial one log line."""
    logger = logging.getLogger(_OPTUNA_OPTIMIZE_LOGGER)
    if not any(isinstance(f, _SurplusFilter) for f in logger.filters):
        logger.addFilter(_SurplusFilter())


def join_all(procs: list, on_exit: Any = None, poll: Any = None, interval: float = 1.0) -> None:
    """Join worker processes in the order they finish (a killed one is reaped at once, not left a zombie).

    Parameters
    ----------
    procs : list of multiprocessing.Process
        Started processes.
    on_exit : callable, optional
        ``on_exit(process)`` after each one is joined (e.g. to fail a killed worker's trial now).
    poll : callable, optional
        ``poll()`` every ``interval`` seconds while processes run (e.g. to update a progress bar).
    interval : float
        Seconds between polls, s.
    """
    from multiprocessing.connection import wait

    pending = list(procs)
    while pending:
        ready = wait([p.sentinel for p in pending], timeout=interval if poll is not None else None)
        if poll is not None:
            poll()
        for p in [p for p in pending if p.sentinel in ready]:
            p.join()
            pending.remove(p)
            if on_exit is not None:
                on_exit(p)


@dataclass
class WorkerJob:
    """What one worker needs to join a study and run trials (picklable, for a spawned process).

    ``objective`` is the trial function of :mod:`analysis.study._objective`
    (``trial -> value``, with the budget ``n_trials``); ``timeout``,
    ``heartbeat_interval`` and ``grace_period`` are in s.
    """

    study_name: str
    storage: str | None
    sampler: str
    seed: int
    worker_index: int
    objective: Any
    timeout: float | None
    heartbeat_interval: int | None
    grace_period: int | None
    quiet: bool = True
    max_consecutive_errors: int = 3
    #: Start the compiled trial loop (:func:`planar_sim.jit.enable`) in this worker.
    jit: bool = False


def _worker_seed(seed: int, worker_index: int, n_existing: int) -> int:
    key = (int(worker_index), zlib.crc32(socket.gethostname().encode()), int(n_existing))
    return int(np.random.SeedSequence(int(seed), spawn_key=key).generate_state(1)[0])


def run_worker(job: WorkerJob, storage_obj: Any = None, on_trial: Callable[[], None] | None = None) -> int:
    """One worker: load the study and optimize until the budget or the timeout; returns trials run.

    ``on_trial()`` is called after each trial (in-process runs only: progress display).
    """
    import optuna

    if job.quiet:
        optuna.logging.set_verbosity(optuna.logging.WARNING)
    quiet_surplus_logs()
    st = (
        storage_obj
        if storage_obj is not None
        else resolve_storage(
            job.storage,
            job.study_name,
            heartbeat_interval=job.heartbeat_interval,
            grace_period=job.grace_period,
        )
    )
    probe = optuna.load_study(study_name=job.study_name, storage=st)
    n_existing = len(probe.get_trials(deepcopy=False))
    sampler = make_sampler(job.sampler, _worker_seed(job.seed, job.worker_index, n_existing))
    from ._stages import make_pruner

    pruner = make_pruner(getattr(job.objective, "pruner", None))
    study = optuna.load_study(study_name=job.study_name, storage=st, sampler=sampler, pruner=pruner)
    with _compiled_loop(job.jit):
        return _optimize_loop(job, study, on_trial)


class _compiled_loop:
    """Context: the compiled trial loop on while a worker runs unless ``CRAWLERGRIP_JIT`` is off
    (:func:`planar_sim.jit.auto_while`: a worker runs trials until its budget); restored after."""

    def __init__(self, on: bool):
        self.on = on
        self.saved: Any = None

    def __enter__(self) -> None:
        if self.on:
            from planar_sim import jit

            self.saved = jit.auto_while(math.inf)
            self.saved.__enter__()

    def __exit__(self, *exc: Any) -> None:
        if self.saved is not None:
            self.saved.__exit__(*exc)


def _optimize_loop(job: WorkerJob, study: Any, on_trial: Callable[[], None] | None) -> int:
    """The trial loop of :func:`run_worker` on a loaded study; returns trials run."""
    from optuna.trial import TrialState

    ran = 0
    consecutive_errors = 0
    last_error = ""
    deadline = None if job.timeout is None else time.monotonic() + job.timeout

    def after_trial(study: Any, trial: Any) -> None:
        nonlocal ran, consecutive_errors, last_error
        ran += 1
        if trial.state == TrialState.FAIL and not trial.user_attrs.get("surplus"):
            consecutive_errors += 1
            last_error = trial.user_attrs.get(BUDGET_FAIL_ATTR, "trial failed")
        elif not trial.user_attrs.get("surplus"):
            consecutive_errors = 0
        if consecutive_errors >= job.max_consecutive_errors:
            study.stop()
        elif budget_count(study.get_trials(deepcopy=False)) >= job.objective.n_trials:
            study.stop()
        if on_trial is not None:
            on_trial()

    def budget_open() -> bool:
        fail_lost_local_trials(study)  # a killed neighbour's trial must not hold the budget
        return budget_count(study.get_trials(deepcopy=False)) < job.objective.n_trials

    while budget_open():
        remaining = None if deadline is None else deadline - time.monotonic()
        if remaining is not None and remaining <= 0:
            break
        # Errors of one design are recorded on its trial (attribute "error") and the worker goes
        # on; several in a row mean a broken setup, and the worker stops.
        study.optimize(
            job.objective, n_trials=None, timeout=remaining, catch=(Exception,), callbacks=[after_trial]
        )
        if consecutive_errors >= job.max_consecutive_errors:
            raise StudyError(
                f"worker {job.worker_index} stopped after {consecutive_errors} failed trials "
                f"in a row; last error: {last_error}"
            )
    return ran


def _worker_main(job: WorkerJob) -> None:
    """A worker process: dies with its parent; ends with one line on stderr, never a traceback."""
    watch_parent()
    try:
        run_worker(job)
    except KeyboardInterrupt:
        sys.exit(130)
    except CrawlergripError as e:
        print(f"crawlergrip: worker {job.worker_index}: error: {e}", file=sys.stderr)
        sys.exit(2)
    except Exception as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else ""
        spec = redact_url(job.storage or default_storage(job.study_name))
        print(
            f"crawlergrip: worker {job.worker_index}: error: study {job.study_name!r} on storage {spec}: "
            f"{type(e).__name__}: {first}",
            file=sys.stderr,
        )
        sys.exit(1)


def run_workers(jobs: list, st: Any, study: Any, poll: Callable[[], None]) -> None:
    """Run the worker jobs: in this process for one job, else one spawned process each.

    Parameters
    ----------
    jobs : list of WorkerJob
        One per local worker.
    st : optuna.storages.BaseStorage
        The opened storage (used by an in-process worker).
    study : optuna.Study
        The study (to fail a killed worker's trial at once).
    poll : callable
        ``poll()`` after each trial of an in-process worker, and once a second while processes run.
    """
    workers = len(jobs)
    if workers == 1:
        run_worker(jobs[0], storage_obj=st, on_trial=poll)
    else:
        ctx = multiprocessing.get_context("spawn")
        procs = [
            ctx.Process(target=_worker_main, args=(j,), name=f"crawlergrip-study-{j.worker_index}")
            for j in jobs
        ]
        for k, p in enumerate(procs):
            try:
                p.start()
            except OSError as e:  # a process limit or no memory: one line, no worker left waiting
                raise start_failed(e, k, workers, procs[:k]) from None
        try:
            join_all(procs, on_exit=lambda p: p.exitcode != 0 and fail_lost_local_trials(study), poll=poll)
        except KeyboardInterrupt:
            for p in procs:
                p.join(timeout=30)
            raise
        bad = [p.exitcode for p in procs if p.exitcode not in (0, None)]
        if bad:
            fail_stale_trials(study)
            raise StudyError(
                f"{len(bad)} of {workers} workers failed (exit codes {bad}); finished trials "
                "are kept; see the trials' 'error' attribute"
            )
