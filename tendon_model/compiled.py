"""The compiled hand model: NumPy and CasADi functions generated from :mod:`tendon_model.symbolic`.

Every function here is compiled once from the one symbolic source, with the
design parameters as *inputs* (so a sweep over designs never recompiles), and
cached per model variant (the design flags ``literal_mp_spring`` and
``literal_stopper``; see :class:`tendon_model.symbolic.Variant`).

State and units
---------------
``q = (theta_M1, theta_I1, theta_M2, theta_I2, theta_c)`` in rad, rad, rad,
rad, m; ``dq`` the four joint rates in rad/s; tensions ``T_m`` (motor side)
and ``T_s`` (slider side) in N. Torques are N m, the crawler force N.

Broadcasting
------------
``q`` has shape ``S + (5,)`` (``S`` may be ``()``), ``dq`` shape ``S + (4,)``;
``T_m`` and ``T_s`` broadcast against ``S``.

* a :class:`~tendon_model.design.GripperDesign` gives results of shape ``S``
  (plus the trailing component axis, e.g. ``S + (5,)``);
* a :class:`~tendon_model.design.DesignBatch` of N designs gives results of
  shape ``(N,) + S``: the outer product, every design at every state.

To pair design ``i`` with state ``i`` instead, pass states of shape
``(N, 5)`` with a batch and take the diagonal, or loop; the outer product is
what sweeps need.

CasADi
------
:func:`casadi_functions` (:mod:`tendon_model.casadi_model`, importable from
here) returns ``casadi.Function`` objects built from the same sympy
expressions (:mod:`tendon_model.signatures`); their design input is the
vector :func:`design_vector` (the fields of
:data:`~tendon_model.symbolic.PARAM_NAMES` in that order).

Fast path
---------
:func:`scalar_model` (:mod:`tendon_model.scalar`, importable from here)
substitutes one design's values into plain ``math`` code for a simulator's
per-step loop (no arrays, a few microseconds per call); the code is generated
by :mod:`tendon_model.scalar_codegen`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np
import sympy as sp

from .casadi_model import casadi_functions
from .casadi_model import sympy_to_casadi as _to_casadi  # noqa: F401  (its name before the split)
from .design import DesignBatch, GripperDesign
from .errors import CrawlergripError, UnknownKeyError
from .friction import DIRECTIONS as DIRECTIONS
from .friction import direction_sign
from .scalar import ScalarModel, scalar_model  # noqa: F401  (re-exported: the fast path lives there)
from .scalar_codegen import _math_template as _math_template
from .scalar_codegen import math_template_source as math_template_source
from .signatures import FUNCTION_SIGNATURES
from .signatures import function_exprs as _exprs
from .signatures import function_key as _key
from .slider import slider_mode
from .symbolic import DEFAULT_VARIANT as DEFAULT_VARIANT
from .symbolic import PARAM_NAMES, Variant

__all__ = [
    "SliderState",
    "ScalarModel",
    "Variant",
    "variant_of",
    "design_vector",
    "actuation_torques",
    "actuation_from_tensions",
    "slider_state",
    "joint_torques",
    "passive_torques",
    "design_derivatives",
    "casadi_functions",
    "scalar_model",
    "FUNCTION_SIGNATURES",
    "actuation_friction",
    "belt_factors",
    "free_belt_tension",
    "direction_sign",
]

Design = GripperDesign | DesignBatch


class SliderState(NamedTuple):
    """The slider of eq. 2-6 at a batch of states (arrays of the result shape).

    Attributes
    ----------
    x_t : numpy.ndarray
        Tendon-end displacement implied by the hand state, m.
    x_s : numpy.ndarray
        Slider position, clipped to ``[0, x_max]``, m.
    T_s : numpy.ndarray
        Slider-side tendon tension, N.
    mode : numpy.ndarray of str
        ``"a"`` (slider at rest), ``"b"`` (slider moving, crawler pulls) or
        ``"c"`` (slider at its end).
    """

    x_t: np.ndarray
    x_s: np.ndarray
    T_s: np.ndarray
    mode: np.ndarray


# NumPy functions


@lru_cache(maxsize=32)
def _numpy_function(name: str, variant: Variant) -> Callable[..., list[Any]]:
    args, outs = _exprs(name, variant)
    f = sp.lambdify(args, list(outs), modules="numpy", cse=True)
    f.__doc__ = (
        f"Compiled '{name}' (variant {tuple(variant)}). Arguments, in order: "
        f"{', '.join(map(str, args))}. Returns a list of {len(outs)} values: "
        f"{', '.join(FUNCTION_SIGNATURES.get(name, ((), ('d(joint)/d(param), param-major',)))[1])}."
    )
    return f


def variant_of(design: Design) -> Variant:
    """The model variant selected by a design's flags."""
    if not isinstance(design, (GripperDesign, DesignBatch)):
        raise CrawlergripError(
            f"design must be a GripperDesign or a DesignBatch, got {type(design).__name__}"
        )
    return Variant(bool(design.literal_mp_spring), bool(design.literal_stopper))


def design_vector(design: GripperDesign) -> np.ndarray:
    """The design's values in :data:`~tendon_model.symbolic.PARAM_NAMES` order (SI), shape (P,).

    This is the ``p`` input of the CasADi functions.
    """
    return np.array([getattr(design, n) for n in PARAM_NAMES], dtype=float)


def _params(design: Design, state_ndim: int) -> list[Any]:
    if isinstance(design, GripperDesign):
        return [getattr(design, n) for n in PARAM_NAMES]
    if isinstance(design, DesignBatch):
        return [design.column(n, state_ndim) for n in PARAM_NAMES]
    raise CrawlergripError(f"design must be a GripperDesign or a DesignBatch, got {type(design).__name__}")


def _state(a: Any, n: int, what: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim < 1 or a.shape[-1] != n:
        raise CrawlergripError(f"{what} must have shape (..., {n}), got {a.shape}")
    return a


def _evaluate(
    name: str, design: Design, arrays: Sequence[np.ndarray], scalars: Sequence[Any], state_ndim: int
) -> np.ndarray:
    """Call compiled ``name`` and stack its outputs on a last axis of the broadcast shape."""
    f = _numpy_function(*_key(name, variant_of(design)))
    params = _params(design, state_ndim)
    cols = [a[..., i] for a in arrays for i in range(a.shape[-1])]
    scalars = [np.asarray(s, dtype=float) for s in scalars]
    out = f(*cols, *scalars, *params)
    shape = np.broadcast_shapes(
        *(np.shape(o) for o in out),
        *(c.shape for c in cols),
        *(s.shape for s in scalars),
        *(np.shape(p) for p in params),
    )
    return np.stack([np.broadcast_to(np.asarray(o, dtype=float), shape) for o in out], axis=-1)


# public NumPy API


def actuation_from_tensions(
    design: Design, q: np.ndarray, T_m: np.ndarray | float, T_s: np.ndarray | float
) -> np.ndarray:
    """Eq. 1 for given tensions: joint actuation torques and crawler force.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,)
        States (theta_M1, theta_I1, theta_M2, theta_I2 in rad; theta_c in m).
    T_m, T_s : array_like or float
        Motor-side and slider-side tendon tensions, N, broadcasting against ``S``.

    Returns
    -------
    numpy.ndarray, shape S + (5,) or (N,) + S + (5,)
        (tau~_M1, tau~_I1, tau~_M2, tau~_I2) in N m and tau_c in N.
    """
    q = _state(q, 5, "q")
    return _evaluate("actuation_from_tensions", design, [q], [T_m, T_s], q.ndim - 1)


def actuation_torques(design: Design, q: np.ndarray, T_m: np.ndarray | float) -> np.ndarray:
    """Eq. 1 with the slider-side tension ``T_s(q)`` of the slider model (eq. 2-6).

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,)
        States, rad and m.
    T_m : array_like or float
        Motor-side tendon tension, N, broadcasting against ``S``.

    Returns
    -------
    numpy.ndarray, shape S + (5,) or (N,) + S + (5,)
        (tau~_M1, tau~_I1, tau~_M2, tau~_I2) in N m and tau_c in N.
    """
    q = _state(q, 5, "q")
    return _evaluate("actuation", design, [q], [T_m], q.ndim - 1)


def slider_state(design: Design, q: np.ndarray) -> SliderState:
    """The slider (eq. 2-6) at the given states.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,)
        States, rad and m.

    Returns
    -------
    SliderState
        Arrays of shape S (or (N,) + S): ``x_t`` and ``x_s`` in m, ``T_s`` in N, ``mode``.
    """
    q = _state(q, 5, "q")
    out = _evaluate("slider", design, [q], [], q.ndim - 1)
    x_max = design.x_max if isinstance(design, GripperDesign) else design.column("x_max", q.ndim - 1)
    return SliderState(out[..., 0], out[..., 2], out[..., 3], slider_mode(out[..., 1], x_max))


def passive_torques(design: Design, q: np.ndarray, dq: np.ndarray | None = None) -> np.ndarray:
    """Springs, parallel-link stopper and damping of eq. 7-10 (no tendon).

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s); its flags select the literal readings.
    q : array_like, shape S + (5,)
        States, rad and m (theta_c is ignored).
    dq : array_like, shape S + (4,), optional
        Joint rates, rad/s; zero when omitted.

    Returns
    -------
    numpy.ndarray, shape S + (4,) or (N,) + S + (4,)
        (tau_M1, tau_I1, tau_M2, tau_I2), N m.
    """
    q = _state(q, 5, "q")
    dq = np.zeros(q.shape[:-1] + (4,)) if dq is None else _state(dq, 4, "dq")
    return _evaluate("passive", design, [q, dq], [], q.ndim - 1)


def joint_torques(
    design: Design, q: np.ndarray, dq: np.ndarray | None, T_m: np.ndarray | float
) -> np.ndarray:
    """Net joint torques of eq. 9-10 and the crawler force, with ``T_s`` from the slider model.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s); its flags select the literal readings.
    q : array_like, shape S + (5,)
        States, rad and m.
    dq : array_like, shape S + (4,), or None
        Joint rates, rad/s (None: zero).
    T_m : array_like or float
        Motor-side tendon tension, N, broadcasting against ``S``.

    Returns
    -------
    numpy.ndarray, shape S + (5,) or (N,) + S + (5,)
        (tau_M1, tau_I1, tau_M2, tau_I2) in N m, then tau_c in N.
    """
    q = _state(q, 5, "q")
    dq = np.zeros(q.shape[:-1] + (4,)) if dq is None else _state(dq, 4, "dq")
    return _evaluate("joint", design, [q, dq], [T_m], q.ndim - 1)


def actuation_friction(
    design: Design,
    q: np.ndarray,
    T_m: np.ndarray | float,
    T_s: np.ndarray | float,
    direction: str | float = "closing",
) -> np.ndarray:
    """Eq. 1 with capstan friction ``mu_t`` along the tendon path, for one sliding direction.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s); ``mu_t`` is read from it.
    q : array_like, shape S + (5,)
        States, rad and m.
    T_m : array_like or float
        Tension at the motor, N.
    T_s : array_like or float
        Tension at the slider, N.
    direction : {"closing", "releasing"} or float
        Sliding of the tendon: ``"closing"`` (+1, towards the motor, tension
        rising), ``"releasing"`` (-1), or a number in [-1, 1].

    Returns
    -------
    numpy.ndarray, shape S + (5,) or (N,) + S + (5,)
        (tau~_M1, tau~_I1, tau~_M2, tau~_I2) in N m and tau_c in N. With
        ``mu_t = 0`` equal to :func:`actuation_from_tensions`.
    """
    q = _state(q, 5, "q")
    sg = direction_sign(direction) if isinstance(direction, str) else direction
    return _evaluate("actuation_friction", design, [q], [T_m, T_s, sg], q.ndim - 1)


def belt_factors(design: Design, q: np.ndarray, direction: str | float = "closing") -> np.ndarray:
    """Tension on the belt's contact face per unit motor and slider tension, shape S + (2,).

    ``[..., 0]`` is ``a_m`` (tip end, per N of ``T_m``) and ``[..., 1]`` ``a_s``
    (IP end, per N of ``T_s``), dimensionless; the belt force is
    ``a_m*T_m - a_s*T_s``. Both are 1 without friction.
    """
    q = _state(q, 5, "q")
    sg = direction_sign(direction) if isinstance(direction, str) else direction
    return _evaluate("belt_factors", design, [q], [sg], q.ndim - 1)


def free_belt_tension(
    design: Design, q: np.ndarray, T_m: np.ndarray | float, direction: str | float = "closing"
) -> np.ndarray:
    """Slider tension of an unloaded (free) belt, ``T_s = T_m*a_m/a_s`` (``tau_c = 0``), N.

    Equals ``T_m`` without friction.
    """
    a = belt_factors(design, q, direction)
    return np.asarray(T_m, dtype=float) * a[..., 0] / a[..., 1]


def design_derivatives(
    design: Design,
    q: np.ndarray,
    T_m: np.ndarray | float,
    dq: np.ndarray | None = None,
    names: Sequence[str] | None = None,
) -> dict[str, np.ndarray]:
    """Derivatives of :func:`joint_torques` with respect to design parameters (symbolic, compiled).

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,)
        States, rad and m.
    T_m : array_like or float
        Motor-side tension, N.
    dq : array_like, shape S + (4,), optional
        Joint rates, rad/s (zero when omitted).
    names : sequence of str, optional
        Parameters to return (default: all of :data:`~tendon_model.symbolic.PARAM_NAMES`).
        ``R_M`` includes its effect through ``r_M = R_M - delta``.

    Returns
    -------
    dict of str to numpy.ndarray
        For each name, an array like :func:`joint_torques`' result: d(torque)/d(parameter)
        in (N m or N) per SI unit of the parameter.
    """
    names = list(PARAM_NAMES if names is None else names)
    for n in names:
        if n not in PARAM_NAMES:
            raise UnknownKeyError("design parameter", n, PARAM_NAMES)
    q = _state(q, 5, "q")
    dq = np.zeros(q.shape[:-1] + (4,)) if dq is None else _state(dq, 4, "dq")
    out = _evaluate("design_derivatives", design, [q, dq], [T_m], q.ndim - 1)
    out = out.reshape(out.shape[:-1] + (len(PARAM_NAMES), 5))
    return {n: out[..., PARAM_NAMES.index(n), :] for n in names}
