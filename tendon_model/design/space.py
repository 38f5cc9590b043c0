"""The paper's search box (its Table I): :class:`DesignSpace` and :data:`DESIGN_SPACE`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..errors import ArgumentError, UnknownKeyError
from .fields import MM_FIELDS, N_PER_MM_FIELDS, OPTIMIZED

__all__ = ["DesignSpace", "DESIGN_SPACE"]


class _Design(Protocol):
    """What a :class:`DesignSpace` reads of a design (a :class:`~tendon_model.design.GripperDesign`)."""

    R_I: float

    def to_vector(self) -> np.ndarray: ...


@dataclass(frozen=True)
class DesignSpace:
    """The box of the 8 optimized parameters (SI), with the dependent bound on ``r_I``.

    Attributes
    ----------
    names : tuple of str
        Parameter names in eq. 1 order.
    units : tuple of str
        SI unit of each parameter.
    lower, upper : numpy.ndarray
        Static bounds, shape (8,), SI. ``upper`` of ``r_I`` is its loosest value
        ``R_I_max - delta``; the real bound is ``R_I - delta``.
    delta : float
        The margin used by the dependent bound, m.
    """

    names: tuple[str, ...] = OPTIMIZED
    units: tuple[str, ...] = ("m", "m", "m", "m", "m", "m", "N/m", "N")
    lower: np.ndarray = field(
        default_factory=lambda: np.array([0.040, 0.060, 0.040, 0.004, 0.008, 0.010, 20.0, 0.1])
    )
    upper: np.ndarray = field(
        default_factory=lambda: np.array([0.080, 0.120, 0.080, 0.011, 0.012, 0.020, 5000.0, 50.0])
    )
    delta: float = 1e-3

    @property
    def dim(self) -> int:
        """Number of parameters (8)."""
        return len(self.names)

    def bounds_mm(self) -> list[tuple[str, float, float, str]]:
        """Rows (name, lower, upper, unit) in the mm convention, for tables."""
        rows = []
        for n, lo, hi in zip(self.names, self.lower, self.upper, strict=True):
            s = 1e3 if n in MM_FIELDS else (1e-3 if n in N_PER_MM_FIELDS else 1.0)
            u = "mm" if n in MM_FIELDS else ("N/mm" if n in N_PER_MM_FIELDS else "N")
            rows.append((n, lo * s, hi * s, u))
        return rows

    def r_I_upper(self, R_I: np.ndarray | float) -> np.ndarray | float:
        """The dependent upper bound of ``r_I``: ``R_I - delta``, m."""
        return R_I - self.delta

    def from_unit(self, U: np.ndarray) -> np.ndarray:
        """Map points of the unit cube to feasible design vectors.

        Parameters
        ----------
        U : array_like, shape (N, 8)
            Points in [0, 1]^8, columns in eq. 1 order.

        Returns
        -------
        numpy.ndarray, shape (N, 8)
            SI design vectors inside the box, always with ``r_I <= R_I - delta``:
            column 3 of ``U`` is read as a fraction of ``r_I``'s dependent range.
        """
        U = np.asarray(U, dtype=float)
        if U.ndim != 2 or U.shape[1] != self.dim:
            raise ArgumentError("U", U.shape, f"must have shape (N, {self.dim})")
        if not np.all(np.isfinite(U)) or np.any(U < 0) or np.any(U > 1):
            raise ArgumentError("U", "out of range", "every entry must be finite and in [0, 1]")
        X = self.lower + U * (self.upper - self.lower)
        hi = self.r_I_upper(X[:, 4])
        X[:, 3] = self.lower[3] + U[:, 3] * (hi - self.lower[3])
        return X

    def to_unit(self, X: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`from_unit` for design vectors inside the space, shape (N, 8)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        U = (X - self.lower) / (self.upper - self.lower)
        hi = self.r_I_upper(X[:, 4])
        U[:, 3] = (X[:, 3] - self.lower[3]) / (hi - self.lower[3])
        return U

    def sample(self, n: int, seed: int | np.random.Generator = 0, method: str = "sobol") -> np.ndarray:
        """Draw ``n`` feasible design vectors (N, 8), seeded; ``n`` is an integer >= 1.

        ``method`` is ``"sobol"`` (scrambled, SciPy's QMC), ``"lhs"`` (Latin
        hypercube) or ``"random"`` (uniform).
        """
        from scipy.stats import qmc

        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ArgumentError("n", n, "must be an integer >= 1 (designs to draw)")
        if isinstance(seed, (bool, np.bool_)):
            raise ArgumentError("seed", seed, "must be an integer >= 0 or a numpy Generator")
        if method == "sobol":
            U = qmc.Sobol(self.dim, scramble=True, seed=seed).random(n)
        elif method == "lhs":
            U = qmc.LatinHypercube(self.dim, seed=seed).random(n)
        elif method == "random":
            U = np.random.default_rng(seed).random((n, self.dim))
        else:
            raise UnknownKeyError("sampling method", method, ["sobol", "lhs", "random"])
        return self.from_unit(U)

    def around(
        self, design: _Design, n: int, spread: float = 0.05, seed: int | np.random.Generator = 0
    ) -> np.ndarray:
        """``n`` feasible design vectors (N, 8) near ``design``, seeded; the first is ``design`` itself.

        The others take normal steps of standard deviation ``spread`` (a fraction
        of each parameter's range) in the unit box, clipped to it: the
        neighbourhood an optimizer's best designs live in, for checking that a
        result holds near an optimum and not only at it.
        """
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise ArgumentError("n", n, "n >= 1 (an integer)")
        if not (math.isfinite(spread) and spread >= 0):
            raise ArgumentError("spread", spread, "spread >= 0")
        u0 = self.to_unit(design.to_vector()[None, :])[0]
        rng = np.random.default_rng(seed)
        U = np.clip(u0 + spread * rng.standard_normal((int(n), u0.size)), 0.0, 1.0)
        U[0] = u0
        return self.from_unit(U)

    def violations(self, design: _Design) -> list[str]:
        """Readable list of the Table I bounds a design violates (empty when inside)."""
        x = design.to_vector()
        out = []
        for n, v, lo, hi in zip(self.names, x, self.lower, self.upper, strict=True):
            if n == "r_I":
                hi = self.r_I_upper(design.R_I)
            if v < lo - 1e-12 or v > hi + 1e-12:
                scale, unit = (
                    (1e3, "mm") if n in MM_FIELDS else ((1e-3, "N/mm") if n in N_PER_MM_FIELDS else (1, "N"))
                )
                out.append(f"{n}={v * scale:.6g} {unit} outside [{lo * scale:.6g}, {hi * scale:.6g}] {unit}")
        return out

    def contains(self, design: _Design) -> bool:
        """True when the design's 8 parameters are inside the box."""
        return not self.violations(design)


#: The paper's Table I search box.
DESIGN_SPACE = DesignSpace()
