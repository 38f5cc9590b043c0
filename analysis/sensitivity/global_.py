"""Global sensitivity over a parameter box: Sobol indices and Morris elementary effects (SALib).

Both methods sample the unit cube and map it with the space's ``from_unit``, so
for :data:`~tendon_model.design.DESIGN_SPACE` the ``r_I <= R_I - delta`` bound
is respected; the inputs the indices refer to are then the unit coordinates,
i.e. for ``r_I`` its fraction of its dependent range ``[4 mm, R_I - delta]``.
Morris effects are per full range of a coordinate.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from tendon_model.design import DESIGN_SPACE
from tendon_model.errors import ArgumentError

from .._util import check_int, json_safe, versions
from ..batch import evaluate_batch

__all__ = [
    "MORRIS_ARRAYS",
    "SOBOL_ARRAYS",
    "BoxSpace",
    "MorrisResult",
    "SobolResult",
    "morris",
    "score_morris",
    "sobol_indices",
]


@dataclass(frozen=True)
class BoxSpace:
    """A box of independent parameters, mapped from the unit cube (``DESIGN_SPACE``'s interface).

    Parameters
    ----------
    names : tuple of str
    lower, upper : tuple of float
        Bounds, in the parameters' units.

    Raises
    ------
    ArgumentError
        Lengths differ, or a lower bound is not below its upper bound.
    """

    names: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __post_init__(self) -> None:
        if not len(self.names) == len(self.lower) == len(self.upper):
            raise ArgumentError("names", len(self.names), "names, lower and upper must have equal lengths")
        for n, lo, hi in zip(self.names, self.lower, self.upper, strict=True):
            if not lo < hi:
                raise ArgumentError(n, (lo, hi), f"low < high must hold, but got (low={lo}, high={hi})")

    @property
    def dim(self) -> int:
        """Number of parameters."""
        return len(self.names)

    def from_unit(self, U: np.ndarray) -> np.ndarray:
        """Map (N, dim) points of the unit cube into the box (the parameters' units)."""
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        return lo + np.asarray(U, dtype=float) * (hi - lo)


def _table(res: Any, arrays: Sequence[str]):
    """Long table of a Sobol or Morris result: output, parameter and one column per (K, D) array."""
    import pandas as pd

    rows = [
        {"output": o, "parameter": p, **{a: getattr(res, a)[k, j] for a in arrays}}
        for k, o in enumerate(res.outputs)
        for j, p in enumerate(res.parameters)
    ]
    return pd.DataFrame(rows)


def _result_dict(res: Any, method: str, arrays: Sequence[str], **counts: Any) -> dict[str, Any]:
    """JSON-able dict of a Sobol or Morris result (NaN as None, by :func:`~analysis._util.json_safe`)."""
    return json_safe(
        {
            "method": method,
            "parameters": res.parameters,
            "outputs": res.outputs,
            **{a: np.atleast_2d(getattr(res, a)) for a in arrays},
            **counts,
            "n_nonfinite": res.n_nonfinite,
            "seed": res.seed,
            "conf_level": res.conf_level,
            "versions": res.versions,
            "wall_time_s": res.wall_time,
        }
    )


#: The (K, D) arrays of a :class:`SobolResult` and of a :class:`MorrisResult`, in table order.
SOBOL_ARRAYS: tuple[str, ...] = ("S1", "S1_conf", "ST", "ST_conf")
MORRIS_ARRAYS: tuple[str, ...] = ("mu", "mu_star", "sigma", "mu_star_conf")


@dataclass(kw_only=True)
class _IndexResult:
    """What a Sobol and a Morris result share past their own fields (keywords only)."""

    #: The result's (K, D) arrays, in table order.
    ARRAYS: ClassVar[tuple[str, ...]] = ()

    conf_level: float = 0.95
    versions: dict[str, str] = field(default_factory=dict)
    wall_time: float = math.nan

    def to_dataframe(self):
        """Long table: output, parameter and one column per array of :attr:`ARRAYS`."""
        return _table(self, self.ARRAYS)


@dataclass
class SobolResult(_IndexResult):
    """First and total order Sobol indices with confidence intervals.

    Attributes
    ----------
    parameters : list of str
        Inputs (unit-cube coordinates of the space).
    outputs : list of str
        Outputs (metrics or scores).
    S1, S1_conf, ST, ST_conf : numpy.ndarray, shape (K, D)
        Indices and the half-widths of their ``conf_level`` bootstrap intervals, dimensionless.
    n_base : int
        SALib's base sample size N (the function ran N (D + 2) times).
    n_nonfinite : numpy.ndarray, shape (K,)
        Non-finite outputs per output; where > 0 the indices are NaN.
    seed, conf_level, versions, wall_time
        Seed, confidence level, package versions and wall time (s).
    """

    parameters: list[str]
    outputs: list[str]
    S1: np.ndarray
    S1_conf: np.ndarray
    ST: np.ndarray
    ST_conf: np.ndarray
    n_base: int
    n_nonfinite: np.ndarray
    seed: int

    ARRAYS = SOBOL_ARRAYS

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (NaN as None)."""
        n_eval = self.n_base * (len(self.parameters) + 2)
        return _result_dict(self, "sobol", SOBOL_ARRAYS, n_base=self.n_base, n_evaluations=n_eval)

    def plot(self, output: str | None = None, ax=None):
        """Bars of S1 and ST with their intervals for one output (default the first); returns the Axes."""
        from ..plotting import plot_sobol

        return plot_sobol(self, output=output, ax=ax)


@dataclass
class MorrisResult(_IndexResult):
    """Morris elementary effects.

    Attributes
    ----------
    parameters, outputs : list of str
    mu, mu_star, sigma, mu_star_conf : numpy.ndarray, shape (K, D)
        Mean effect, mean absolute effect, its standard deviation and the
        half-width of the ``conf_level`` bootstrap interval of ``mu_star``,
        in output units per full range of the (unit-cube) coordinate.
    trajectories, num_levels : int
    n_nonfinite : numpy.ndarray, shape (K,)
    seed, conf_level, versions, wall_time
        Seed, confidence level, package versions and wall time (s).
    """

    parameters: list[str]
    outputs: list[str]
    mu: np.ndarray
    mu_star: np.ndarray
    sigma: np.ndarray
    mu_star_conf: np.ndarray
    trajectories: int
    num_levels: int
    n_nonfinite: np.ndarray
    seed: int

    ARRAYS = MORRIS_ARRAYS

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (NaN as None)."""
        return _result_dict(
            self,
            "morris",
            MORRIS_ARRAYS,
            trajectories=self.trajectories,
            n_evaluations=self.trajectories * (len(self.parameters) + 1),
            num_levels=self.num_levels,
        )

    def plot(self, output: str | None = None, ax=None):
        """mu* against sigma for one output (default the first), with labels; returns the Axes."""
        from ..plotting import plot_morris

        return plot_morris(self, output=output, ax=ax)


def _problem(space: Any) -> dict[str, Any]:
    return {"num_vars": space.dim, "names": list(space.names), "bounds": [[0.0, 1.0]] * space.dim}


def _run(
    fn: Callable,
    space: Any,
    U: np.ndarray,
    keys: Sequence[str],
    analyze: Callable[..., Mapping[str, Any]],
    *,
    seed: int,
    conf_level: float = 0.95,
    num_resamples: int = 200,
    vectorized: bool = True,
    output_names: Sequence[str] | None = None,
    executor: cf.Executor | None = None,
    workers: int | None = None,
    out: str | Path | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Evaluate ``fn`` at the unit-cube points ``U`` and run a SALib ``analyze`` on each output.

    ``analyze(y, **bootstrap)`` gets one output column and SALib's common
    keywords (``seed``, ``conf_level``, ``num_resamples``, ``print_to_console``).
    The keyword-only arguments but ``seed`` are the ``**options`` of
    :func:`sobol_indices` and :func:`morris`, with their defaults. Returns the
    fields the two results share: ``parameters``, ``outputs``, ``n_nonfinite``,
    ``conf_level``, ``versions`` and one (K, D) array per key. An output with any non-finite value is not
    analysed and its arrays are NaN.
    """
    X = space.from_unit(U)
    if vectorized:
        Y = np.asarray(fn(X), dtype=float)
        Y = Y[:, None] if Y.ndim == 1 else Y
    else:
        Y = evaluate_batch(fn, X, executor=executor, workers=workers, out=out, progress=progress)
    k = Y.shape[1]
    res = {key: np.full((k, space.dim), np.nan) for key in keys}
    bad = np.sum(~np.isfinite(Y), axis=0)
    for i in range(k):
        if bad[i]:
            continue
        si = analyze(
            Y[:, i], seed=seed, conf_level=conf_level, num_resamples=num_resamples, print_to_console=False
        )
        for key in keys:
            res[key][i] = np.asarray(si[key], dtype=float)
    names = list(output_names) if output_names is not None else getattr(fn, "output_names", None)
    if names is None or len(names) != k:
        names = [f"y{i}" for i in range(k)] if k > 1 else ["y"]
    return {
        "parameters": list(space.names),
        "outputs": list(names),
        "n_nonfinite": bad,
        "conf_level": conf_level,
        "versions": versions(),
        **res,
    }


def sobol_indices(
    fn: Callable,
    space: Any = DESIGN_SPACE,
    n: int = 1024,
    seed: int = 0,
    **options: Any,
) -> SobolResult:
    """Sobol indices (first and total order) of ``fn`` over ``space``.

    Parameters
    ----------
    fn : callable
        ``vectorized``: ``fn(X)`` with X (M, D) in the space's units returns
        (M,) or (M, K). Otherwise ``fn(x)`` per row, run by
        :func:`~analysis.batch.evaluate_batch` on ``executor``/``workers``.
    space : object with ``names``, ``dim`` and ``from_unit``
        Default :data:`~tendon_model.design.DESIGN_SPACE`.
    n : int
        SALib's base sample size N (>= 2; a power of two keeps the Sobol
        sequence balanced). The function runs N (D + 2) times.
    seed : int
        Seed of the scrambled Sobol sequence and of the bootstrap (>= 0).
    **options
        Keywords only, the same for :func:`morris`:

        - ``conf_level`` (float, default 0.95): confidence level of the intervals, in (0, 1);
        - ``num_resamples`` (int, default 200): bootstrap resamples;
        - ``vectorized`` (bool, default True): ``fn`` takes the whole sample;
        - ``output_names`` (sequence of str): default ``fn.output_names`` if present;
        - ``executor``, ``workers``, ``out``, ``progress``: as for
          :func:`~analysis.batch.evaluate_batch` (row-wise functions only).

    Returns
    -------
    SobolResult

    Raises
    ------
    ArgumentError
        ``n`` or ``seed`` out of range.
    """
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    n = check_int("samples", n, 2)
    seed = check_int("seed", seed, 0)
    t0 = time.perf_counter()
    problem = _problem(space)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*balance properties.*")
        U = sobol_sample.sample(problem, n, calc_second_order=False, scramble=True, seed=seed)

    def analyze(y: np.ndarray, seed: int, **bootstrap: Any) -> Any:
        # SALib (1.6) takes seed 0 for "no seed" (``if seed:``) and then draws the bootstrap from
        # NumPy's global state; a Generator is always used, and default_rng(seed) is the very
        # stream SALib makes of any other seed, so only seed 0 changes: it becomes reproducible.
        rng = np.random.default_rng(seed)
        return sobol_analyze.analyze(problem, y, calc_second_order=False, seed=rng, **bootstrap)

    res = _run(fn, space, U, SOBOL_ARRAYS, analyze, seed=seed, **options)
    return SobolResult(n_base=n, seed=seed, wall_time=time.perf_counter() - t0, **res)


def morris(
    fn: Callable,
    space: Any = DESIGN_SPACE,
    trajectories: int = 20,
    seed: int = 0,
    num_levels: int = 4,
    **options: Any,
) -> MorrisResult:
    """Morris elementary-effects screening of ``fn`` over ``space``.

    Parameters
    ----------
    fn, space, **options
        As for :func:`sobol_indices`.
    trajectories : int
        Number of Morris trajectories r (>= 2); the function runs r (D + 1) times.
    seed : int
        Seed of the trajectories and of the bootstrap (>= 0).
    num_levels : int
        Grid levels p (even, >= 2).

    Returns
    -------
    MorrisResult

    Raises
    ------
    ArgumentError
        ``trajectories``, ``seed`` or ``num_levels`` out of range.
    """
    from SALib.analyze import morris as morris_analyze
    from SALib.sample import morris as morris_sample

    trajectories = check_int("trajectories", trajectories, 2)
    seed = check_int("seed", seed, 0)
    num_levels = check_int("num_levels", num_levels, 2)
    if num_levels % 2:
        raise ArgumentError("num_levels", num_levels, "must be even")
    t0 = time.perf_counter()
    problem = _problem(space)
    U = morris_sample.sample(problem, trajectories, num_levels=num_levels, seed=seed)

    def analyze(y: np.ndarray, **bootstrap: Any) -> Any:
        return morris_analyze.analyze(problem, U, y, num_levels=num_levels, **bootstrap)

    res = _run(fn, space, U, MORRIS_ARRAYS, analyze, seed=seed, **options)
    return MorrisResult(
        trajectories=trajectories,
        num_levels=num_levels,
        seed=seed,
        wall_time=time.perf_counter() - t0,
        **res,
    )


def score_morris(
    trajectories: int = 4,
    seed: int = 0,
    objects: Sequence[str] | None = None,
    trials: int = 2,
    protocol: Any = None,
    executor: cf.Executor | None = None,
    workers: int | None = None,
    out: str | Path | None = None,
    progress: bool | None = None,
    trial_fn: Callable | None = None,
    num_levels: int = 4,
) -> MorrisResult:
    """Morris screening of the simulated score over ``DESIGN_SPACE``, batch-evaluated.

    Each design is scored by :class:`~analysis.scoring.ScoreFunction` with the
    same base seed (common random numbers), designs in parallel on the
    executor. A design with invalid trials is scored from its valid trials
    (Morris cannot take NaN); the output ``n_invalid`` says how many there were.

    Parameters
    ----------
    trajectories : int
        Morris trajectories r; r * 9 designs are scored (each ``len(objects) * trials`` trials).
    seed : int
        Seed of the trajectories, of the bootstrap and of every score.
    objects, trials, protocol, trial_fn
        As for :func:`~analysis.scoring.score_design`.
    executor, workers, out, progress
        As for :func:`~analysis.batch.evaluate_batch` (``out`` lets a long run resume).
    num_levels : int
        Morris grid levels.

    Returns
    -------
    MorrisResult
        Outputs ``score``, ``mean`` (m), ``minimum`` (m), ``n_invalid`` and each object's mean height (m).
    """
    from ..scoring import ScoreFunction

    f = ScoreFunction(
        objects=tuple(objects) if objects is not None else None,
        trials=trials,
        seed=seed,
        protocol=protocol,
        invalid="valid_trials",
        trial_fn=trial_fn,
    )
    return morris(
        f,
        DESIGN_SPACE,
        trajectories=trajectories,
        seed=seed,
        num_levels=num_levels,
        vectorized=False,
        executor=executor,
        workers=workers,
        out=out,
        progress=progress,
    )
