"""The statics metrics as a vectorized function of the design vector, the input of every method here."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from tendon_model.design import DesignBatch
from tendon_model.errors import UnknownKeyError

from ..screening import batch_metrics

__all__ = ["MetricFunction", "metric_names"]


def metric_names(include_flags: bool = False) -> list[str]:
    """Names of the statics metrics (``tendon_model.statics.METRICS``); flags (bool) left out by default.

    Parameters
    ----------
    include_flags : bool
        Also list the boolean metrics (e.g. ``stopper_holds_all``).

    Returns
    -------
    list of str
    """
    from tendon_model.statics.metrics import METRICS

    return [k for k, (unit, _) in METRICS.items() if include_flags or unit != "bool"]


@dataclass(frozen=True)
class MetricFunction:
    """Vectorized X (N, 8) -> Y (N, K) of statics metrics (SI), picklable.

    Parameters
    ----------
    metrics : tuple of str, optional
        Metric names; default every non-flag metric.
    constants : tuple of (str, value)
        Non-optimized design fields (SI).
    metrics_fn : callable, optional
        ``DesignBatch -> metrics``; default :func:`tendon_model.statics.design_metrics`.
    """

    metrics: tuple[str, ...] | None = None
    constants: tuple[tuple[str, Any], ...] = ()
    metrics_fn: Callable | None = None

    def __post_init__(self) -> None:
        if self.metrics is None:
            object.__setattr__(self, "metrics", tuple(metric_names()))
        elif self.metrics_fn is None:
            valid = metric_names(include_flags=True)
            for m in self.metrics:
                if m not in valid:
                    raise UnknownKeyError("metric", m, valid)

    @property
    def output_names(self) -> list[str]:
        """The metric names, in output order."""
        return list(self.metrics)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """The metrics of the design vectors ``X`` (N, 8; SI), shape (N, K), SI units."""
        m = batch_metrics(DesignBatch.from_vectors(np.atleast_2d(X), **dict(self.constants)), self.metrics_fn)
        for k in self.metrics:
            if k not in m:
                raise UnknownKeyError("metric", k, sorted(m))
        return np.stack([m[k] for k in self.metrics], axis=1)
