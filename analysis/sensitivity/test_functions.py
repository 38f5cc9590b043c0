"""Test functions with known sensitivity indices (SALib's habit): Ishigami.

The Ishigami function runs through the very same code path as the metrics and
the score (:func:`analysis.sensitivity.sobol_indices` over :data:`ISHIGAMI_SPACE`),
so its analytic indices check that path.
"""

from __future__ import annotations

import math

import numpy as np

from .global_ import BoxSpace

__all__ = ["ISHIGAMI_SPACE", "ishigami", "ishigami_indices"]

#: The Ishigami function's domain, [-pi, pi]^3.
ISHIGAMI_SPACE = BoxSpace(("x1", "x2", "x3"), (-math.pi,) * 3, (math.pi,) * 3)


def ishigami(X: np.ndarray, a: float = 7.0, b: float = 0.1) -> np.ndarray:
    """The Ishigami function ``sin x1 + a sin^2 x2 + b x3^4 sin x1``.

    Parameters
    ----------
    X : array_like, shape (N, 3)
        Points of :data:`ISHIGAMI_SPACE` (dimensionless).
    a, b : float
        The function's constants (Ishigami & Homma 1990: 7 and 0.1).

    Returns
    -------
    numpy.ndarray, shape (N, 1)
    """
    X = np.atleast_2d(X)
    y = np.sin(X[:, 0]) + a * np.sin(X[:, 1]) ** 2 + b * X[:, 2] ** 4 * np.sin(X[:, 0])
    return y[:, None]


def ishigami_indices(a: float = 7.0, b: float = 0.1) -> dict[str, np.ndarray]:
    """Analytic first and total order Sobol indices of :func:`ishigami` (Ishigami & Homma 1990).

    Parameters
    ----------
    a, b : float
        The function's constants.

    Returns
    -------
    dict
        ``{"S1": (3,), "ST": (3,)}``, dimensionless.
    """
    pi = math.pi
    V1 = 0.5 * (1 + b * pi**4 / 5) ** 2
    V2 = a**2 / 8
    V13 = b**2 * pi**8 * (1 / 18 - 1 / 50)
    V = V1 + V2 + V13
    return {"S1": np.array([V1, V2, 0.0]) / V, "ST": np.array([V1 + V13, V2, V13]) / V}
