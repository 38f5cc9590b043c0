"""Conventions of the transmission friction shared by the symbolic model, the statics and the simulator.

The friction terms themselves (capstan friction along the tendon path, joint
Coulomb friction) are derived in :mod:`tendon_model.symbolic.capstan`. This
module holds the two conventions every user of them agrees on, in plain
Python (no sympy, no NumPy), so that the simulator's fast path
(:mod:`tendon_model.scalar`) and the symbolic source can both import them:

* the *sliding direction* of a quasi-static loading path
  (:data:`DIRECTIONS`, :func:`direction_sign`): ``"closing"`` (tension rising,
  the tendon slides towards the motor) is ``+1``, ``"releasing"`` ``-1``;
* the simulator's *smoothing* of the friction direction: ``tanh(u / V_EPS)``
  for the tendon's speed ``u`` over a piece of its path and
  ``tanh(dtheta / W_EPS)`` for a joint rate (:data:`V_EPS`, :data:`W_EPS`).
"""

from __future__ import annotations

from .errors import UnknownKeyError

__all__ = ["V_EPS", "W_EPS", "DIRECTIONS", "direction_sign"]

#: Regularization speed of the simulator's smooth sliding direction ``tanh(u / V_EPS)``, m/s.
V_EPS = 0.02
#: Regularization rate of the simulator's smooth joint-friction direction ``tanh(dtheta / W_EPS)``, rad/s.
W_EPS = 0.5

#: Loading directions of quasi-statics and their sliding sign (tendon towards the motor: +1).
DIRECTIONS: dict[str, float] = {"closing": 1.0, "releasing": -1.0}


def direction_sign(direction: str) -> float:
    """The sliding sign of a loading direction: ``"closing"`` (tension rising) +1, ``"releasing"`` -1.

    Raises
    ------
    UnknownKeyError
        Any other name.
    """
    if direction not in DIRECTIONS:
        raise UnknownKeyError("direction", direction, list(DIRECTIONS))
    return DIRECTIONS[direction]
