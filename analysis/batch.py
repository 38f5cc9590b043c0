"""Batch evaluation: X (N, D) -> Y (N, K) on any :class:`concurrent.futures.Executor`.

One contract for every expensive evaluation in the package (SALib's model
contract): a function ``fn`` maps one row ``x`` of shape (D,) to a result of
shape (K,) (or a scalar, K = 1), and :func:`evaluate_batch` maps it over the
rows of ``X``. The executor can be a process pool (the default, over all
cores), a thread pool, or a ``dask.distributed`` client's executor
(``client.get_executor()``): the numbers do not depend on which, nor on the
number of workers, because every row is a pure function of its inputs.

Results can be appended to a CSV table as they finish (``out=``). Each row is
written with a single ``write`` call on an append-mode file and flushed to
disk, and a reader ignores a trailing line without its newline, so a crash
never leaves a half row that is read back. A rerun with the same file skips
the rows already done: the key of a row is a hash of the design vector and of
the evaluation configuration (see :func:`row_key`). Ctrl-C cancels what has
not started, keeps what has finished, and raises :class:`KeyboardInterrupt`.

A table records the settings it was written with in a sidecar
``<table>.settings.json`` (:func:`batch_settings`: the objects, trials,
seed, a digest of the protocol, the randomization, the invalid-trial rule
and the constants of a score batch, from the evaluation's ``config``). A
rerun whose settings differ is refused with a :class:`BatchError` naming
what differs, so one file never mixes two result sets; a table without a
sidecar (written before sidecars existed) is resumed as before.
"""

from __future__ import annotations

import atexit
import concurrent.futures as cf
import json
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tendon_model.errors import ArgumentError, UnknownKeyError

from ._procs import cores, kill_processes, pool_initializer, start_failed
from ._util import check_workers
from .batch_table import (
    _KEY_COL,
    _ROW_COL,
    BatchError,
    _check_settings,
    _config_text,
    _load_done,
    _names,
    _Table,
    batch_settings,
    read_batch_table,
    row_key,
    settings_path,
)
from .progress import progress_bar

__all__ = [
    "evaluate_batch",
    "map_tasks",
    "row_key",
    "read_batch_table",
    "batch_settings",
    "settings_path",
    "default_workers",
    "shared_pool",
    "close_shared_pools",
    "BatchError",
]


def default_workers() -> int:
    """Number of worker processes used when none is given: all cores (at least 1)."""
    return cores()


def make_pool(workers: int | None) -> cf.Executor:
    """A new process pool of ``workers`` processes (all cores by default).

    Its workers ignore Ctrl-C (the parent cancels) and die with the parent
    (:func:`analysis._procs.pool_initializer`).
    """
    n = default_workers() if workers is None else int(workers)
    return cf.ProcessPoolExecutor(max_workers=n, initializer=pool_initializer)


def _submit(ex: cf.Executor, fn: Callable[..., Any], args: tuple) -> cf.Future:
    """``ex.submit(fn, *args)``; a pool whose processes the system refuses to start is one error.

    A process pool starts its processes at the first submit. When ``fork``
    fails there (a process limit, no memory) the processes already started
    would wait for work forever and keep the command from exiting: they are
    killed and :class:`analysis._procs.WorkerStartError` says so.
    """
    try:
        return ex.submit(fn, *args)
    except OSError as e:
        procs = list((getattr(ex, "_processes", None) or {}).values())
        wanted = getattr(ex, "_max_workers", len(procs) + 1)
        for k, pool in list(_SHARED.items()):
            if pool is ex:
                del _SHARED[k]
        err = start_failed(e, len(procs), wanted, procs)
        try:
            ex.shutdown(wait=False, cancel_futures=True)
        except Exception:  # noqa: BLE001 - a half-started pool may not shut down cleanly
            pass
        raise err from None


_SHARED: dict[int, cf.ProcessPoolExecutor] = {}


def shared_pool(workers: int | None = None) -> cf.Executor:
    """The process pool of this size that :func:`map_tasks` keeps across calls.

    A pool's workers start once and keep what they compiled (the scalar model
    templates, the per-design caches), so the second score of a session does
    not pay the start-up again. The pool is shut down at exit, or at once when
    a call using it is interrupted or fails (:func:`close_shared_pools`).

    Parameters
    ----------
    workers : int, optional
        Number of processes (default: all cores).

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
    """
    n = default_workers() if workers is None else int(workers)
    pool = _SHARED.get(n)
    if pool is None or getattr(pool, "_broken", False) or getattr(pool, "_shutdown_thread", False):
        pool = _SHARED[n] = make_pool(n)
    return pool


def close_shared_pools(wait: bool = True) -> None:
    """Shut down the pools :func:`shared_pool` keeps (called at exit; safe to call any time)."""
    while _SHARED:
        _, pool = _SHARED.popitem()
        pool.shutdown(wait=wait, cancel_futures=True)


atexit.register(close_shared_pools)


def map_tasks(
    fn: Callable[..., Any],
    args: Sequence[tuple],
    executor: cf.Executor | None = None,
    workers: int | None = None,
    progress: bool | None = False,
    desc: str | None = None,
    max_in_flight: int | None = None,
) -> Iterator[tuple[int, Any]]:
    """Run ``fn(*args[i])`` for every i and yield ``(i, result)`` as they finish.

    Parameters
    ----------
    fn : callable
        A picklable function (module-level, or a picklable callable object)
        when the executor runs in other processes.
    args : sequence of tuple
        Positional arguments of each call.
    executor : concurrent.futures.Executor, optional
        Where to run. ``None``: in this process when ``workers == 1``, else the
        :func:`shared_pool` of ``workers`` processes (default: all cores), which
        stays up for the next call.
    workers : int, optional
        Number of processes of the default pool; ignored with ``executor``.
    progress : bool or None
        Show a tqdm bar on stderr: True always, None only when stderr is a terminal
        (:mod:`analysis.progress`).
    desc : str, optional
        Label of the bar.
    max_in_flight : int, optional
        Most calls submitted but not finished at once (bounds memory and makes
        Ctrl-C prompt). Default: 4 per worker, at least 8.

    Yields
    ------
    (int, object)
        Index into ``args`` and the call's result, in completion order.

    Notes
    -----
    On :class:`KeyboardInterrupt` (or when the consumer stops iterating) the
    calls not yet started are cancelled and the shared pool is shut down (the
    next call starts a new one), so no interrupted work keeps running in it.
    """
    check_workers(workers)
    args = list(args)
    if not args:
        return
    bar = progress_bar(len(args), desc, progress, initial=0)
    try:
        if executor is None and workers == 1:
            for i, a in enumerate(args):
                r = fn(*a)
                bar.update(1)
                yield i, r
            return
        own = executor is None
        ex = shared_pool(workers) if own else executor
        limit = max_in_flight or max(8, 4 * (workers or default_workers()))
        pending: dict[cf.Future, int] = {}
        todo = iter(enumerate(args))
        try:
            exhausted = False
            while True:
                while not exhausted and len(pending) < limit:
                    nxt = next(todo, None)
                    if nxt is None:
                        exhausted = True
                        break
                    i, a = nxt
                    pending[_submit(ex, fn, a)] = i
                if not pending:
                    break
                done, _ = cf.wait(list(pending), return_when=cf.FIRST_COMPLETED)
                for f in done:
                    i = pending.pop(f)
                    r = f.result()
                    bar.update(1)
                    yield i, r
        finally:
            for f in pending:
                f.cancel()
            if own and pending:
                # Interrupted or failed: do not leave running work in a pool the next call reuses,
                # nor wait for it (a trial runs for seconds): its processes are killed.
                kill_processes((getattr(ex, "_processes", None) or {}).values())
                close_shared_pools(wait=False)
    finally:
        bar.close()


def _as_row(y: Any) -> np.ndarray:
    a = np.atleast_1d(np.asarray(y, dtype=float))
    if a.ndim != 1:
        raise BatchError(f"an evaluation must return a scalar or a 1-D array, got shape {a.shape}")
    return a


def evaluate_batch(
    fn: Callable[[np.ndarray], Any],
    X: np.ndarray,
    executor: cf.Executor | None = None,
    workers: int | None = None,
    out: str | Path | None = None,
    progress: bool | None = None,
    config: Any = None,
    on_error: str = "raise",
) -> np.ndarray:
    """Evaluate ``fn`` on every row of ``X``: the X (N, D) -> Y (N, K) contract.

    Parameters
    ----------
    fn : callable
        ``fn(x)`` with ``x`` of shape (D,) returns a scalar or an array of
        shape (K,). Must be picklable for a process pool or a dask cluster
        (a module-level function or a callable object). Optional attributes
        ``input_names``/``output_names`` name the table columns, and
        ``config`` (a JSON-able value, or a method returning one) identifies
        the evaluation settings in the row keys.
    X : array_like, shape (N, D)
        Input rows (design vectors in SI units, eq. 1 order, for D = 8).
    executor : concurrent.futures.Executor, optional
        Any executor, e.g. ``client.get_executor()`` of ``dask.distributed``.
        ``None``: a process pool of ``workers`` processes (default all cores),
        or this process alone when ``workers == 1``.
    workers : int, optional
        Size of the default pool (>= 1); ignored when ``executor`` is given.
    out : str or Path, optional
        CSV table to append finished rows to (columns ``key``, ``row``, the D
        inputs, the K outputs; SI values, the unit in the column name where known: design
        fields as ``l_D_m``, ``k_s_N_per_m``, ``T_pt_N``, outputs by ``fn.output_units``).
        Tables with bare column names (crawlergrip 0.2) are resumed as before. Rows whose key
        is already in it are not evaluated again; their stored outputs are returned.
    progress : bool or None
        Show a tqdm progress bar on stderr: True always, False never, None (default) only when
        stderr is a terminal (:mod:`analysis.progress`).
    config : JSON-able, optional
        Evaluation configuration that enters the row keys; default
        ``fn.config`` or else the function's qualified name. Change it when
        the settings change, or old rows would be reused.
    on_error : {"raise", "nan"}
        What a failing row does: stop the batch (finished rows are kept), or
        give NaN outputs and stay out of the table (a rerun retries it).

    Returns
    -------
    numpy.ndarray, shape (N, K)
        Outputs in the order of the rows of ``X``.

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C, after cancelling pending rows; finished rows stay in ``out``.
    BatchError
        When a row fails and ``on_error == "raise"``.
    """
    if on_error not in ("raise", "nan"):
        raise UnknownKeyError("on_error", on_error, ["raise", "nan"])
    check_workers(workers)
    X = np.asarray(X, dtype=float)
    if X.ndim != 2:
        raise ArgumentError("X", X.shape, "must have shape (N, D)")
    n, d = X.shape
    ctext = _config_text(fn, config)
    keys = [row_key(x, ctext) for x in X]
    done: dict[str, np.ndarray] = {}
    header = None
    path = Path(out) if out is not None else None
    if path is not None:
        header, done = _load_done(path, d)
        _check_settings(path, batch_settings(ctext), existing=header is not None)
    results: dict[int, np.ndarray] = {i: done[k] for i, k in enumerate(keys) if k in done}
    todo = [i for i in range(n) if i not in results]
    k_out = len(next(iter(done.values()))) if done else None
    table: _Table | None = None
    failed: set[int] = set()

    def record(i: int, y: np.ndarray) -> None:
        nonlocal k_out, table, header
        if k_out is None:
            k_out = len(y)
        if len(y) != k_out:
            raise BatchError(f"row {i}: evaluation returned {len(y)} outputs, expected {k_out}")
        results[i] = y
        if path is not None:
            if table is None:
                if header is None:
                    header = [
                        _KEY_COL,
                        _ROW_COL,
                        *_names(fn, "input_names", d, "x"),
                        *_names(fn, "output_names", k_out, "y"),
                    ]
                table = _Table(path, header)
            table.append(keys[i], i, X[i], y)

    desc = getattr(fn, "desc", None) or "batch"
    bar = progress_bar(n, desc, progress if todo else False, initial=n - len(todo))
    c = json.loads(ctext)  # a score batch: the compiled trial loop where its trials pay back (planar_sim.jit)
    per_row = len(c["objects"]) * c["trials"] if isinstance(c, dict) and c.get("kind") == "score" else 0
    n_tr = per_row * len(todo) / (1 if executor is None and workers == 1 else workers or default_workers())
    tasks = map_tasks(_guarded, [(fn, X[i], on_error, n_tr) for i in todo], executor, workers, progress=False)
    try:
        for j, r in tasks:
            i = todo[j]
            bar.update(1)
            if isinstance(r, _Failure):
                if on_error == "raise":
                    raise BatchError(f"row {i} (x = {X[i].tolist()}) failed: {r.message}")
                failed.add(i)
                continue
            record(i, _as_row(r))
    finally:
        tasks.close()
        bar.close()
        if table is not None:
            table.close()
    if k_out is None:
        k_out = 1
    Y = np.full((n, k_out), np.nan)
    for i, y in results.items():
        Y[i] = y
    return Y


class _Failure:
    """An exception raised by a row, carried back as a value (pickles everywhere)."""

    def __init__(self, message: str):
        self.message = message


def _guarded(fn: Callable, x: np.ndarray, on_error: str, trials: float = 0.0) -> Any:
    if trials:  # the trials of a score batch this process runs (planar_sim.jit.auto)
        from planar_sim import jit

        jit.auto(trials)
    try:
        return np.asarray(fn(x), dtype=float)
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as e:  # noqa: BLE001 - reported with its row by the caller
        return _Failure(f"{type(e).__name__}: {e}")
