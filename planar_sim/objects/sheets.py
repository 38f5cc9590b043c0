"""Flexible sheets: the chain of rigid segments a sheet is simulated as, and its beam reference (SI).

A ``sheet`` is a chain of N rigid segments of length ``l = L/N`` joined by
pivots with rotary springs ``k = E I / l`` and rotary dampers
(:func:`sheet_chain`, the same for every engine); :func:`default_segments`
picks N; :func:`cantilever_tip_deflection` is the Euler-Bernoulli reference
the chain is tested against. See :mod:`planar_sim.objects` ("Flexible sheets").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from tendon_model.errors import CrawlergripError
from tendon_model.materials import material

__all__ = [
    "SHEET_SEGMENT_LENGTH",
    "SHEET_DAMPING_RATIO",
    "MAX_SEGMENTS",
    "SheetChain",
    "sheet_chain",
    "default_segments",
    "cantilever_tip_deflection",
]

#: Target segment length of a sheet's default chain, m (:func:`default_segments`).
SHEET_SEGMENT_LENGTH: float = 0.010
#: Damping ratio of a sheet joint's rotary damper, against the joint's own mode
#: (the fastest of the chain; slower bending modes are damped less). Not a
#: material value: it keeps the chain from ringing at the solver's step.
SHEET_DAMPING_RATIO: float = 0.5
#: Largest omega * h of a sheet joint's fastest mode at the default Pymunk step
#: (measured: a clamped chain matches its statics to 1% up to 1.56, is 20% off at 3.1)
#: h = 0.25 ms for the default segment count (Chipmunk's rotary spring is explicit).
_SHEET_OMEGA_H: float = 1.0
_DEFAULT_PHYSICS_DT: float = 2.5e-4
#: Most segments a sheet may be cut into.
MAX_SEGMENTS: int = 101


class _Sheet(Protocol):
    """What the chain reads of an object (a :class:`~planar_sim.objects.ObjectSpec`), SI."""

    kind: str
    name: str
    width: float
    thickness: float
    depth: float
    density: float
    material: str
    segments: int

    @property
    def mass(self) -> float: ...


def default_segments(obj: _Sheet) -> int:
    """The default segment count of a sheet: about :data:`SHEET_SEGMENT_LENGTH` each, odd, stable.

    The odd count nearest ``L / SHEET_SEGMENT_LENGTH`` (at least 3), lowered
    (by 2 at a time, not below 3) until the chain's fastest joint mode has
    ``omega * h <= 1`` at the default Pymunk step ``h`` = 0.25 ms
    (:attr:`SheetChain.omega_max`): Chipmunk's rotary spring is explicit, and a
    stiff sheet cut fine would ring. A sheet too stiff even at 3 segments keeps
    3; :func:`planar_sim.world.build_world` then refuses it at the trial's step.

    Parameters
    ----------
    obj : ObjectSpec
        A sheet (its ``segments`` is ignored).

    Returns
    -------
    int
    """
    n = max(3, int(round(obj.width / SHEET_SEGMENT_LENGTH)))
    if n % 2 == 0:
        n += 1 if obj.width / SHEET_SEGMENT_LENGTH >= n else -1
        n = max(3, n)
    n = min(n, MAX_SEGMENTS)
    while n > 3 and _chain(obj, n).omega_max * _DEFAULT_PHYSICS_DT > _SHEET_OMEGA_H:
        n -= 2
    return n


@dataclass(frozen=True)
class SheetChain:
    """The rigid-segment chain of a flexible sheet (SI), engine-independent.

    Attributes
    ----------
    segments : int
        Number of rigid segments (odd).
    segment_length : float
        ``L / segments``, m.
    bending_stiffness : float
        ``E I = E T^3 / 12 * depth``, N m^2 (the whole depth).
    joint_stiffness : float
        Rotary spring of each of the ``segments - 1`` joints, ``E I / segment_length``, N m/rad.
    joint_damping : float
        Rotary damper of each joint, ``2 * SHEET_DAMPING_RATIO * sqrt(k * I_c / 4)``, N m s/rad
        (``I_c/4``: the effective inertia of the joint's fastest, alternating mode).
    segment_mass : float
        kg.
    segment_moment : float
        Moment of inertia of one segment about its centre, ``m (l^2 + T^2) / 12``, kg m^2.
    omega_max : float
        Angular frequency of the fastest mode (neighbouring segments turning
        against each other), ``sqrt(4 k / I_c)``, rad/s.
    """

    segments: int
    segment_length: float
    bending_stiffness: float
    joint_stiffness: float
    joint_damping: float
    segment_mass: float
    segment_moment: float
    omega_max: float

    def centres(self, x0: float = 0.0) -> list[float]:
        """x of each segment's centre for a flat sheet centred at ``x0``, m, left to right."""
        L = self.segments * self.segment_length
        return [x0 - L / 2 + (i + 0.5) * self.segment_length for i in range(self.segments)]


def _chain(obj: _Sheet, n: int) -> SheetChain:
    E = material(obj.material).youngs_modulus
    if E is None:
        raise CrawlergripError(f"material {obj.material!r} has no Young's modulus: it cannot be a sheet")
    ell = obj.width / n
    EI = E * obj.thickness**3 / 12.0 * obj.depth
    k = EI / ell
    m = obj.mass / n
    I_c = m * (ell**2 + obj.thickness**2) / 12.0
    c = 2.0 * SHEET_DAMPING_RATIO * math.sqrt(k * I_c / 4.0)
    return SheetChain(n, ell, EI, k, c, m, I_c, math.sqrt(4.0 * k / I_c))


def sheet_chain(obj: _Sheet) -> SheetChain:
    """The chain a sheet is simulated as (any engine): segments, springs, dampers, masses.

    Parameters
    ----------
    obj : ObjectSpec
        A ``sheet`` object.

    Returns
    -------
    SheetChain

    Raises
    ------
    CrawlergripError
        ``obj`` is not a sheet.
    """
    if obj.kind != "sheet":
        raise CrawlergripError(f"object {obj.name} is a {obj.kind}, not a sheet: it has no chain")
    return _chain(obj, obj.segments)


def cantilever_tip_deflection(
    obj: _Sheet, length: float, tip_load: float = 0.0, gravity: float = 9.81
) -> float:
    """Euler-Bernoulli tip deflection of a sheet clamped at one end, small deflections, m.

    ``q L^4 / (8 E I) + P L^3 / (3 E I)`` with ``q = density * g * T * depth``
    (its own weight per unit length, N/m), ``P = tip_load`` (N) and
    ``E I = E T^3 / 12 * depth`` (N m^2): the reference the sheet chain of any
    engine is checked against.

    Parameters
    ----------
    obj : ObjectSpec
        A sheet (its material's Young's modulus, thickness, depth and density).
    length : float
        Free length from the clamp to the tip, m.
    tip_load : float
        Load at the tip, N, downwards.
    gravity : float
        m/s^2 (0: the tip load alone).

    Returns
    -------
    float
        Downward deflection of the tip, m.
    """
    E = material(obj.material).youngs_modulus
    if E is None:
        raise CrawlergripError(f"material {obj.material!r} has no Young's modulus")
    EI = E * obj.thickness**3 / 12.0 * obj.depth
    q = obj.density * gravity * obj.thickness * obj.depth
    return q * length**4 / (8.0 * EI) + tip_load * length**3 / (3.0 * EI)
