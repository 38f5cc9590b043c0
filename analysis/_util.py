"""Plumbing shared by the modules of ``analysis``: argument checks, versions, JSON, redaction.

One home for each: the integer and float checks and the version collector are
``tendon_model._util``'s (so the simulator uses the same rules), the URL
redaction is :mod:`analysis.redact`'s, and :func:`json_safe` is the only JSON
sanitizer of the package.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from tendon_model._util import CORE_PACKAGES, check_float, check_int, versions

from .redact import redact_text, redact_url

__all__ = [
    "CORE_PACKAGES",
    "check_float",
    "check_int",
    "check_workers",
    "json_safe",
    "redact_text",
    "redact_url",
    "versions",
]


def check_workers(workers: Any, name: str = "workers") -> int | None:
    """A worker count: ``None`` (the default) or an integer in [1, :func:`analysis._procs.max_workers`].

    Otherwise an :class:`~tendon_model.errors.ArgumentError` naming ``name``
    and the bound, with its reason: more than
    :data:`~analysis._procs.MAX_WORKERS_PER_CORE` processes per core only
    compete for the cores, each with its own memory.
    """
    from tendon_model.errors import ArgumentError

    from ._procs import MAX_WORKERS_PER_CORE, cores, max_workers

    n = check_int(name, workers, 1, allow_none=True)
    if n is not None and n > max_workers():
        raise ArgumentError(
            name,
            n,
            f"must be <= {max_workers()} ({MAX_WORKERS_PER_CORE} per core of this machine's {cores()}: "
            "more processes only compete for the cores, each holding its own copy of the model)",
        )
    return n


def json_safe(value: Any) -> Any:
    """``value`` with only JSON types: NumPy scalars to Python, tuples to lists, keys to str.

    JSON has no infinity or NaN. An infinite float is written as the string
    ``"inf"`` or ``"-inf"`` (a threshold that is never reached is not the same as a
    missing one); NaN, which means "not available", becomes ``null``. Anything
    else that JSON cannot hold is written as its ``str``.
    """
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_safe(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        if math.isnan(f):
            return None
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return f
    if value is None or isinstance(value, str):
        return value
    return str(value)
