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
    "check_memory",
    "memory_bytes",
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


def memory_bytes() -> int | None:
    """The memory a process may use, bytes: the physical memory, or a smaller address-space limit.

    None when neither is known (not a POSIX system).
    """
    import os
    import resource

    total = None
    try:
        total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        pass
    try:
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft != resource.RLIM_INFINITY and soft > 0:
            total = soft if total is None else min(total, soft)
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        pass
    return total


def _size(n: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def check_memory(name: str, count: int, bytes_each: float, what: str, fraction: float = 0.5) -> int:
    """Refuse a size whose arrays would not fit in memory, before they are allocated.

    Parameters
    ----------
    name : str
        The argument as the user wrote it (``"--samples"``).
    count : int
        The size asked for.
    bytes_each : float
        Memory per unit of ``count``, bytes (an estimate of the arrays that grow with it).
    what : str
        What is allocated, for the message (``"the table of designs"``).
    fraction : float
        The part of :func:`memory_bytes` the arrays may take.

    Returns
    -------
    int
        ``count``.

    Raises
    ------
    ArgumentError
        Naming the argument, the memory it needs and what this machine has.
    """
    from tendon_model.errors import ArgumentError

    total = memory_bytes()
    need = float(count) * float(bytes_each)
    if total is not None and need > fraction * total:
        most = int(fraction * total // bytes_each)
        raise ArgumentError(
            name,
            count,
            f"must be <= {most} here: {what} would need about {_size(need)} of memory "
            f"({bytes_each:g} bytes each), more than {fraction:.0%} of the {_size(total)} "
            "this process may use",
        )
    return count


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
