"""The crawler belt and the slider that terminates the tendon, as the simulator integrates them.

Belt model
----------
The crawler is one continuous belt running along the inner face of finger 2's
DP and around its tip. In the world it is a light rigid body (the *belt
body*) riding on the DP: a groove joint lets it slide along the DP axis and a
gear joint turns it with the DP. Its shapes are the belt's contact surfaces
(the inner face and the tip arc), standing ``BELT_PROUD`` proud of the DP so
that an object touching the inner face or the tip touches the belt. Because
its sliding speed is a real degree of freedom of the contact solver, the
friction the object exerts on the belt is implicit in Pymunk's solve (no
lagged force feedback, no chatter when the belt is jammed). After every step
the slide is added to the belt coordinate ``theta_c`` and the body is put
back at its nominal place on the DP (it never drifts by more than one step's
travel, well below the collision slop).

The belt's equation along its direction (towards the palm positive) is::

    m_b * dv/dt = T_m - T_s(x_t) - b_c * v + F_objects

with ``m_b`` the belt mass (``TrialProtocol.belt_mass``, a regularisation of
the massless belt: 5 g), ``b_c`` a small viscous drag (``belt_drag``,
0.5 N s/m) and ``F_objects`` the friction of the objects, applied by the
contact solver. The tendon part is integrated implicitly: with
``x_t' = x_t + dt*(v' + w)`` (``w`` the rate of ``x_t`` due to the joints),
:func:`belt_update` solves

    m_b*(v' - v)/dt + b_c*v' + T_s(x_t') = T_m

exactly on the piecewise-linear slider law of eq. 2-6, so the stiff
compliance ``K`` (modes a and c, the slider's two stops) needs no small time
step. With the belt unloaded ``T_s -> T_m``: the belt is free.

The slider law itself comes from :func:`tendon_model.scalar.scalar_model`;
:class:`SliderLaw` only lists its linear pieces (break points and slopes) so
that the implicit update can be solved in closed form, and a test checks it
against ``scalar_model(design).slider`` point by point.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from tendon_model.design import GripperDesign

__all__ = ["SliderLaw", "BeltStep", "belt_step", "belt_update", "BELT_PROUD"]

#: How far the belt surface stands proud of the DP outline, m.
BELT_PROUD: float = 0.3e-3


@dataclass(frozen=True)
class SliderLaw:
    """The slider-side tension ``T_s(x_t)`` of eq. 2-6 as four linear pieces (SI).

    ``T_s = slope[i]*x_t + offset[i]`` on ``breaks[i-1] < x_t <= breaks[i]``
    (piece 0 below ``breaks[0]``, piece 3 above ``breaks[2]``). Pieces 0 and 1
    are mode (a) (slack tendon, then the compliance ``K`` stretched against the
    slider's rest stop), piece 2 mode (b), piece 3 mode (c).

    Attributes
    ----------
    K, k_s, T_pt, x_max : float
        Compliance (N/m), slider spring rate (N/m), pretension (N), stroke (m).
    breaks : tuple of float
        ``(0, T_pt/K, (x_max*(K + k_s) + T_pt)/K)``, m.
    slopes : tuple of float
        N/m of each piece.
    offsets : tuple of float
        N of each piece.
    """

    K: float
    k_s: float
    T_pt: float
    x_max: float
    breaks: tuple[float, float, float]
    slopes: tuple[float, float, float, float]
    offsets: tuple[float, float, float, float]

    @classmethod
    def from_design(cls, design: GripperDesign) -> SliderLaw:
        """The pieces for one design's ``K``, ``k_s``, ``T_pt`` and ``x_max``."""
        K, k, T, X = design.K, design.k_s, design.T_pt, design.x_max
        breaks = (0.0, T / K, (X * (K + k) + T) / K)
        slopes = (0.0, K, K * k / (K + k), K)
        offsets = (0.0, 0.0, K * T / (K + k), -K * X)
        return cls(K, k, T, X, breaks, slopes, offsets)

    def piece(self, x_t: float) -> int:
        """Index of the linear piece holding ``x_t`` (0-1: mode a, 2: mode b, 3: mode c)."""
        b0, b1, b2 = self.breaks
        return 0 if x_t <= b0 else 1 if x_t <= b1 else 2 if x_t < b2 else 3

    def tension(self, x_t: float) -> float:
        """``T_s(x_t)``, N."""
        i = self.piece(x_t)
        return self.slopes[i] * x_t + self.offsets[i]

    def position(self, x_t: float) -> float:
        """Slider position ``x_s(x_t)`` clipped to ``[0, x_max]``, m."""
        i = self.piece(x_t)
        if i <= 1:
            return 0.0
        if i == 3:
            return self.x_max
        return (self.K * x_t - self.T_pt) / (self.K + self.k_s)


class BeltStep(NamedTuple):
    """The constants of :func:`belt_update` for one slider law, belt and time step.

    Attributes
    ----------
    c : float
        ``mass/dt + drag``, N s/m.
    thresholds : (float, float, float)
        The right-hand side (N) below which the step ends on piece 0, 1 or 2 of the law.
    den : (float, float, float, float)
        ``c/dt + slope`` of each piece, N/m.
    slopes, offsets : tuple of float
        The law's pieces (:attr:`SliderLaw.slopes`, N/m, and :attr:`SliderLaw.offsets`, N).
    """

    c: float
    thresholds: tuple[float, float, float]
    den: tuple[float, ...]
    slopes: tuple[float, ...]
    offsets: tuple[float, ...]


def belt_step(law: SliderLaw, mass: float, drag: float, dt: float) -> BeltStep:
    """The constants of :func:`belt_update` (computed once per trial by the trial loop).

    Parameters
    ----------
    law : SliderLaw
        The slider law.
    mass : float
        Belt mass, kg.
    drag : float
        Belt viscous drag, N s/m.
    dt : float
        Time step, s.
    """
    c = mass / dt + drag
    A = c / dt
    b0, b1, b2 = law.breaks
    s, o = tuple(law.slopes), tuple(law.offsets)
    thresholds = (A * b0, A * b1 + s[1] * b1, A * b2 + s[2] * b2 + o[2])
    return BeltStep(c, thresholds, tuple(A + si for si in s), s, o)


def belt_update(
    law: SliderLaw, x_t: float, v: float, w: float, T_m: float, mass: float, drag: float, dt: float
) -> tuple[float, float, int]:
    """One implicit Euler step of the belt against the slider (no object forces).

    Parameters
    ----------
    law : SliderLaw
        The slider law.
    x_t : float
        Tendon-end displacement now, m.
    v : float
        Belt speed now (towards the palm positive), m/s.
    w : float
        Rate of ``x_t`` due to the joints (``d x_t/dt`` at fixed ``theta_c``), m/s.
    T_m : float
        Motor-side tension, N.
    mass : float
        Belt mass, kg (> 0 or ``drag`` > 0).
    drag : float
        Belt viscous drag, N s/m.
    dt : float
        Time step, s.

    Returns
    -------
    v_new : float
        Belt speed at the end of the step, m/s.
    T_s : float
        Slider-side tension at the end of the step, N.
    piece : int
        Linear piece of the slider law at the end of the step (see :class:`SliderLaw`).

    Notes
    -----
    The trial step (:mod:`planar_sim.step`) takes the constants from :func:`belt_step` once
    per trial and writes out the four lines above in its loop; a change to them must be made
    there too (the golden fingerprints, ``tests/integration/test_golden_outputs.py``, would
    show it).
    """
    k = belt_step(law, mass, drag, dt)
    rhs = T_m + mass * v / dt + k.c * (x_t / dt + w)
    r0, r1, r2 = k.thresholds
    i = 0 if rhs <= r0 else 1 if rhs <= r1 else 2 if rhs < r2 else 3
    x_new = (rhs - k.offsets[i]) / k.den[i]
    return (x_new - x_t) / dt - w, k.slopes[i] * x_new + k.offsets[i], i
