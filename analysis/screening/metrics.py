"""The statics design metrics of many designs, as a dict of arrays (what screening and sensitivity read)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from tendon_model.design import DesignBatch
from tendon_model.errors import ArgumentError

from ..batch import map_tasks

__all__ = ["METRICS_CHUNK", "batch_metrics", "compute_metrics", "default_metrics_fn", "metrics_dict"]

#: Designs per call of the metrics function in :func:`compute_metrics` (bounds memory; one task each).
METRICS_CHUNK = 20000


def default_metrics_fn() -> Callable[[DesignBatch], Any]:
    """:func:`tendon_model.statics.design_metrics`, imported on first use (``DesignBatch -> metrics``)."""
    from tendon_model.statics import design_metrics

    return design_metrics


def metrics_dict(res: Any) -> dict[str, np.ndarray]:
    """Whatever a metrics function returns, as a dict of 1-D float arrays.

    Parameters
    ----------
    res : mapping, DesignMetrics or DataFrame
        A mapping of name to values, an object with ``to_dict`` or
        ``to_dataframe``, or a table with ``columns``.

    Returns
    -------
    dict of str to numpy.ndarray
        Each metric, shape (N,), in the units it came in (SI for the statics metrics).
    """
    if isinstance(res, Mapping):
        d = dict(res)
    elif hasattr(res, "to_dict") and not hasattr(res, "columns"):
        d = dict(res.to_dict())
    elif hasattr(res, "to_dataframe"):
        df = res.to_dataframe()
        d = {c: df[c].to_numpy() for c in df.columns}
    elif hasattr(res, "columns"):
        d = {c: res[c].to_numpy() for c in res.columns}
    else:
        raise TypeError(f"cannot read design metrics from {type(res).__name__}")
    return {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in d.items()}


def batch_metrics(batch: DesignBatch, metrics_fn: Callable | None = None) -> dict[str, np.ndarray]:
    """The metrics of a batch of designs as a dict of arrays (what screening and sensitivity evaluate).

    Parameters
    ----------
    batch : DesignBatch
        The designs (SI).
    metrics_fn : callable, optional
        ``DesignBatch -> metrics``; default :func:`default_metrics_fn` (looked up here
        on each call, so that replacing it in this module replaces it everywhere).

    Returns
    -------
    dict of str to numpy.ndarray
        Each metric, shape (N,), as :func:`metrics_dict` (SI for the statics metrics).
    """
    return metrics_dict((metrics_fn or default_metrics_fn())(batch))


def compute_metrics(
    X: np.ndarray,
    metrics_fn: Callable | None = None,
    constants: Mapping[str, Any] | None = None,
    chunk: int = METRICS_CHUNK,
    workers: int = 1,
    progress: bool = False,
) -> dict[str, np.ndarray]:
    """Statics design metrics of many design vectors.

    Parameters
    ----------
    X : array_like, shape (N, 8)
        Design vectors (SI, eq. 1 order).
    metrics_fn : callable, optional
        ``DesignBatch -> metrics``; default :func:`tendon_model.statics.design_metrics`.
    constants : mapping, optional
        Non-optimized design fields (SI) for every design, e.g. ``{"x_max": 0.015}``.
    chunk : int
        Designs per call (bounds memory).
    workers : int
        Processes over chunks (1: this process).
    progress : bool
        tqdm bar over chunks on stderr.

    Returns
    -------
    dict of str to numpy.ndarray
        Each metric, shape (N,), SI units (see ``tendon_model.statics.METRICS``).
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] != 8:
        raise ArgumentError("X", X.shape, "must have shape (N, 8)")
    parts = [(metrics_fn, X[i : i + chunk], dict(constants or {})) for i in range(0, len(X), chunk)]
    out: list[dict[str, np.ndarray] | None] = [None] * len(parts)
    for i, r in map_tasks(_metrics_chunk, parts, workers=workers, progress=progress, desc="metrics"):
        out[i] = r
    if not out:
        return {}
    keys = list(out[0])
    return {k: np.concatenate([o[k] for o in out]) for k in keys}


def _metrics_chunk(
    metrics_fn: Callable | None, X: np.ndarray, constants: dict[str, Any]
) -> dict[str, np.ndarray]:
    return batch_metrics(DesignBatch.from_vectors(X, **constants), metrics_fn)
