"""Small checks and facts shared by the three packages: integer and float arguments, versions.

It lives at the bottom of the import arrows (``tendon_model``) so that
``planar_sim`` and ``analysis`` can use the same rules; ``analysis._util``
re-exports it. The checks raise the error class the caller passes
(:class:`~tendon_model.errors.ArgumentError` by default), so a protocol field
raises a :class:`~tendon_model.errors.ProtocolError` and a design field a
:class:`~tendon_model.errors.DesignError`, each naming the field and the bound.
"""

from __future__ import annotations

import functools
import importlib.metadata
import math
import platform
from typing import Any

import numpy as np

from .errors import ArgumentError

#: Packages whose versions shape a result, in the order results list them.
CORE_PACKAGES: tuple[str, ...] = ("crawlergrip", "numpy", "scipy", "pymunk", "casadi", "SALib")


def check_int(
    name: str,
    value: Any,
    lo: int | None = None,
    hi: int | None = None,
    *,
    allow_none: bool = False,
    error: type[Exception] = ArgumentError,
    what: str = "",
) -> Any:
    """``value`` as a Python int, or ``error`` naming ``name`` and the bound.

    Parameters
    ----------
    name : str
        The argument's name as the user wrote it (``"workers"``, ``"--samples"``).
    value : int
        A Python or NumPy integer. ``bool`` is refused (``True`` is not a count),
        and so are floats, even integral ones: a count typed as ``3.0`` is a
        mistake somewhere upstream.
    lo, hi : int, optional
        Inclusive bounds.
    allow_none : bool
        Return ``None`` unchanged instead of refusing it.
    error : exception class
        Raised as ``error(name, value, bound)``;
        :class:`~tendon_model.errors.ArgumentError` by default.
    what : str
        Added to the bound in parentheses, e.g. ``"trials per object"``.

    Returns
    -------
    int or None
    """
    if value is None and allow_none:
        return None
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if ok:
        ok = (lo is None or value >= lo) and (hi is None or value <= hi)
    if not ok:
        raise error(name, value, _bound("an integer", lo, hi, what, allow_none))
    return int(value)


def check_float(
    name: str,
    value: Any,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    allow_none: bool = False,
    error: type[Exception] = ArgumentError,
    what: str = "",
) -> Any:
    """``value`` as a finite Python float, or ``error`` naming ``name`` and the bound.

    Parameters
    ----------
    name : str
        The argument's name.
    value : float
        A real number (int, float or NumPy scalar; not ``bool``, NaN or infinite).
    lo, hi : float, optional
        Bounds, inclusive (``lo`` exclusive when ``lo_open``).
    lo_open : bool
        ``value > lo`` instead of ``value >= lo``.
    allow_none, error, what
        As :func:`check_int`.

    Returns
    -------
    float or None
    """
    if value is None and allow_none:
        return None
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
    if ok:
        v = float(value)
        ok = math.isfinite(v) and (lo is None or (v > lo if lo_open else v >= lo)) and (hi is None or v <= hi)
    if not ok:
        raise error(name, value, _bound("a finite number", lo, hi, what, allow_none, lo_open))
    return float(value)


def _bound(kind: str, lo: Any, hi: Any, what: str, allow_none: bool, lo_open: bool = False) -> str:
    """``"must be an integer >= 1"``, ``"must be a finite number in [0, 1]"``, ``"must be None or ..."``."""
    if lo is not None and hi is not None:
        rng = f" in ({lo:g}, {hi:g}]" if lo_open else f" in [{lo:g}, {hi:g}]"
    elif lo is not None:
        rng = f" > {lo:g}" if lo_open else f" >= {lo:g}"
    elif hi is not None:
        rng = f" <= {hi:g}"
    else:
        rng = ""
    head = f"None or {kind}" if allow_none else kind
    return f"must be {head}{rng}" + (f" ({what})" if what else "")


@functools.cache
def _version(package: str) -> str:
    if package == "python":
        return platform.python_version()
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def versions(*extra: str, packages: tuple[str, ...] = CORE_PACKAGES) -> dict[str, str]:
    """Versions of Python and the packages that shape a result (looked up once per process).

    Parameters
    ----------
    *extra : str
        More distributions to list after ``packages`` (e.g. ``"optuna"``).
    packages : tuple of str
        The base list; :data:`CORE_PACKAGES` by default.

    Returns
    -------
    dict
        ``{"python": "3.11.9", "crawlergrip": "0.2.0", ...}``; a package that is
        not installed maps to ``"not installed"``.
    """
    return {p: _version(p) for p in ("python", *packages, *extra)}
