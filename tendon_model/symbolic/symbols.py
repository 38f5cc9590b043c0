"""The symbols of the symbolic model: state, rates, tensions, design parameters, model variants.

Every other module of :mod:`tendon_model.symbolic` builds its expressions from
these, so a symbol exists once: the state ``Q`` (rad, rad, rad, rad, m), the
joint rates ``DQ`` (rad/s), the tensions ``T_M``, ``T_S`` (N), the design
parameters ``PARAMS`` (SI, in :data:`PARAM_NAMES` order), the sliding
direction ``SIGMA`` and the belt speed ``DTHETA_C`` (m/s) of the friction terms.
"""

from __future__ import annotations

from dataclasses import fields
from typing import NamedTuple

import sympy as sp

from ..design import GripperDesign

__all__ = [
    "Variant",
    "DEFAULT_VARIANT",
    "Q",
    "DQ",
    "T_M",
    "T_S",
    "PARAM_NAMES",
    "PARAMS",
    "P",
    "SIGMA",
    "DTHETA_C",
]


class Variant(NamedTuple):
    """Which reading of eq. 7-10 to use (both False: this project's corrected reading).

    Attributes
    ----------
    literal_mp_spring : bool
        MP spring ``-k_e*(theta_M + theta_ofs)`` as printed, instead of
        ``-k_e*(theta_M + theta_e_ofs)``.
    literal_stopper : bool
        Stopper branch ``+K'*(theta_I - theta~_I)`` as printed (it pushes the
        joint further past the stop), instead of ``-K'*(theta_I - theta~_I)``.
    """

    literal_mp_spring: bool = False
    literal_stopper: bool = False


DEFAULT_VARIANT = Variant(False, False)

theta_M1, theta_I1, theta_M2, theta_I2 = sp.symbols("theta_M1 theta_I1 theta_M2 theta_I2", real=True)
theta_c = sp.Symbol("theta_c", real=True)
#: The hand state, rad/rad/rad/rad/m.
Q: tuple[sp.Symbol, ...] = (theta_M1, theta_I1, theta_M2, theta_I2, theta_c)
#: Joint rates, rad/s.
DQ: tuple[sp.Symbol, ...] = sp.symbols("dtheta_M1 dtheta_I1 dtheta_M2 dtheta_I2", real=True)
#: Motor-side and slider-side tendon tensions, N.
T_M = sp.Symbol("T_m", real=True)
T_S = sp.Symbol("T_s", real=True)

#: The numeric design fields that enter the model, in the order of compiled arguments.
PARAM_NAMES: tuple[str, ...] = tuple(
    f.name for f in fields(GripperDesign) if f.name not in ("literal_mp_spring", "literal_stopper")
)
#: One positive real symbol per entry of :data:`PARAM_NAMES`.
PARAMS: tuple[sp.Symbol, ...] = tuple(sp.Symbol(n, positive=True) for n in PARAM_NAMES)
#: The parameter symbols by name; ``P["r_M"]`` is the expression ``R_M - delta``.
P: dict[str, sp.Expr] = dict(zip(PARAM_NAMES, PARAMS, strict=True))
P["r_M"] = P["R_M"] - P["delta"]

#: Sliding direction of the tendon for quasi-statics: +1 towards the motor (tension
#: rising, closing), -1 towards the slider (releasing), 0 frictionless.
SIGMA = sp.Symbol("sigma", real=True)
#: Belt speed ``d theta_c / dt`` (towards the palm, i.e. the tendon towards the motor), m/s.
DTHETA_C = sp.Symbol("dtheta_c", real=True)
