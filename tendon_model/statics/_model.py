"""Adapters between the statics and the compiled model / kinematics (private).

Statics evaluates every design at *its own* postures, so its arrays carry the
design axis first: states of shape ``(N,) + S' + (5,)`` with ``N`` designs.
:class:`PairedBatch` is a :class:`~tendon_model.design.DesignBatch` whose
:meth:`column` broadcasts against that leading axis (design ``i`` with the
states ``q[i]``) instead of forming the outer product; the compiled functions
and the kinematics read design fields only through ``column``, so they work
unchanged.

The generalized forces used everywhere in statics are

* tendon: :func:`tendon_model.compiled.actuation_from_tensions` (eq. 1, the
  one source of the tension -> torque map), and
* springs: the spring branch of eq. 7-10 *without* the stiff stopper gain
  (:func:`tendon_model.symbolic.passive_torque_exprs` with ``stopper=False``),
  because statics enforces the stops with explicit multipliers.

Transmission friction (``mu_t``, ``F_sl``, ``tau_f``; docs/model.md) enters
through the same three doors, for the batch's loading *direction* (``+1``
closing: tension rising; ``-1`` releasing), which :func:`as_paired` stores on
the :class:`PairedBatch`:

* :func:`act` is :func:`tendon_model.compiled.actuation_friction` when any
  ``mu_t > 0`` (else today's eq. 1, bit for bit);
* :func:`springs` adds the joints' Coulomb friction
  (:func:`tendon_model.symbolic.joint_friction_exprs`);
* :meth:`PairedBatch.column` returns ``T_pt + direction*F_sl`` for ``"T_pt"``:
  the slider starts to move (and stops) at a pretension raised (closing) or
  lowered (releasing) by its friction, which every slider formula of statics
  then uses;
* :func:`free_tension` is the slider tension of an unloaded belt,
  ``T_m*a_m/a_s`` (``T_m`` without friction).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from .. import compiled, symbolic
from ..design import DesignBatch, GripperDesign
from ..errors import CrawlergripError, DesignError

__all__ = [
    "PairedBatch",
    "as_paired",
    "act",
    "act_terms",
    "spring_terms",
    "finger1_separates",
    "springs",
    "slider",
    "joint_dim",
    "free_tension",
    "has_capstan",
    "has_friction",
]


class PairedBatch(DesignBatch):
    """A design batch paired element-wise with states whose first axis is the design axis."""

    __slots__ = ("_sigma", "_param_cols")

    @property
    def sigma(self) -> float:
        """Loading direction of the friction terms: +1 closing (tension rising), -1 releasing."""
        return getattr(self, "_sigma", 1.0)

    def column(self, name: str, state_ndim: int = 1) -> np.ndarray:
        """Field ``name`` shaped ``(N,) + (1,) * (state_ndim - 1)``.

        The states it meets have shape ``(N,) + S'``, so ``state_ndim = 1 + len(S')``.
        ``"T_pt"`` is the slider's effective pretension ``T_pt + sigma*F_sl``.
        """
        if name == "r_M":
            a = self.r_M
        elif name == "T_pt" and np.any(self._data["F_sl"] != 0):
            a = self._data["T_pt"] + self.sigma * self._data["F_sl"]
        else:
            a = self._data[name]
        return a.reshape((self._n,) + (1,) * max(state_ndim - 1, 0))

    def take(self, idx: np.ndarray) -> PairedBatch:
        """The sub-batch of designs ``idx`` (int indices or bool mask), unvalidated view."""
        out = object.__new__(PairedBatch)
        data = {k: (v if isinstance(v, bool) else v[idx]) for k, v in self._data.items()}
        object.__setattr__(out, "_data", data)
        n = len(next(v for v in data.values() if not isinstance(v, bool)))
        object.__setattr__(out, "_n", n)
        object.__setattr__(out, "_sigma", self.sigma)
        return out

    def _cache(self) -> dict:
        cache = getattr(self, "_param_cols", None)
        if cache is None:
            cache = {}
            object.__setattr__(self, "_param_cols", cache)
        return cache

    def param_columns(self, state_ndim: int) -> list[np.ndarray]:
        """:meth:`column` of every field of :data:`~tendon_model.symbolic.PARAM_NAMES`, in order (cached).

        Parameters
        ----------
        state_ndim : int
            Dimensions of the paired states before their component axis.

        Returns
        -------
        list of numpy.ndarray
            The ``p`` arguments of the compiled functions, each shaped
            ``(N,) + (1,) * (state_ndim - 1)``, SI units of each field.
        """
        cache = self._cache()
        cols = cache.get(state_ndim)
        if cols is None:
            cols = cache[state_ndim] = [self.column(n, state_ndim) for n in symbolic.PARAM_NAMES]
        return cols

    def flag(self, name: str) -> bool:
        """A property of the whole batch, computed once.

        Parameters
        ----------
        name : {"capstan", "tau_f", "finger1"}
            ``"capstan"``: some ``mu_t`` is non-zero; ``"tau_f"``: some joint friction
            ``tau_f`` is non-zero; ``"finger1"``: :func:`finger1_separates` holds for the
            batch's model variant.

        Returns
        -------
        bool
        """
        cache = self._cache()
        v = cache.get(name)
        if v is None:
            if name == "capstan":
                v = bool(np.any(self._data["mu_t"] != 0))
            elif name == "tau_f":
                v = bool(np.any(self._data["tau_f"] != 0))
            elif name == "finger1":
                v = finger1_separates(tuple(compiled.variant_of(self)))
            else:
                raise KeyError(name)
            cache[name] = v
        return v


def as_paired(
    design: GripperDesign | DesignBatch,
    direction: str | None = None,
    mu_t: Any = None,
    F_sl: Any = None,
    tau_f: Any = None,
) -> tuple[PairedBatch, bool]:
    """``(paired batch, single)``: a GripperDesign becomes a batch of one, ``single=True``.

    Parameters
    ----------
    design : GripperDesign, DesignBatch or PairedBatch
        The design(s).
    direction : {"closing", "releasing"}, optional
        Loading direction for the friction terms (default: the batch's own, or
        ``"closing"``).
    mu_t, F_sl, tau_f : float or array_like, optional
        Friction constants replacing the designs' (capstan coefficient, 1;
        slider friction, N; joint friction, N m; each >= 0).
    """
    if (
        isinstance(design, PairedBatch)
        and direction is None
        and mu_t is None
        and F_sl is None
        and tau_f is None
    ):
        return design, False
    if isinstance(design, PairedBatch):
        batch, single = design, False
    elif isinstance(design, GripperDesign):
        batch, single = DesignBatch.from_designs([design]), True
    elif isinstance(design, DesignBatch):
        batch, single = design, False
    else:
        raise CrawlergripError(
            f"design must be a GripperDesign or a DesignBatch, got {type(design).__name__}"
        )
    data = dict(batch._data)
    for name, v in (("mu_t", mu_t), ("F_sl", F_sl), ("tau_f", tau_f)):
        if v is None:
            continue
        a = np.broadcast_to(np.asarray(v, dtype=float), (batch._n,)).copy()
        if np.any(~np.isfinite(a)) or np.any(a < 0) or (name == "mu_t" and np.any(a > 2.0)):
            bound = "0 <= mu_t <= 2" if name == "mu_t" else f"{name} >= 0 (finite)"
            raise DesignError(name, float(a.flat[0]) if a.size else v, bound)
        a.setflags(write=False)
        data[name] = a
    sigma = (
        compiled.direction_sign(direction)
        if direction is not None
        else (design.sigma if isinstance(design, PairedBatch) else 1.0)
    )
    out = object.__new__(PairedBatch)
    object.__setattr__(out, "_data", data)
    object.__setattr__(out, "_n", batch._n)
    object.__setattr__(out, "_sigma", float(sigma))
    return out, single


def has_capstan(db: PairedBatch) -> bool:
    """True when any design of the batch has ``mu_t > 0``."""
    if isinstance(db, PairedBatch):
        return db.flag("capstan")
    return bool(np.any(db._data["mu_t"] != 0))


def has_friction(db: PairedBatch) -> bool:
    """True when any design of the batch has a non-zero ``mu_t``, ``F_sl`` or ``tau_f``."""
    return any(bool(np.any(db._data[n] != 0)) for n in ("mu_t", "F_sl", "tau_f"))


def joint_dim(q: np.ndarray) -> int:
    """``state_ndim`` of a paired state array ``(N,) + S' + (5,)``."""
    return q.ndim - 1


def act(db: PairedBatch, q: np.ndarray, T_m: Any, T_s: Any) -> np.ndarray:
    """Eq. 1 (tendon torques and crawler force) at paired states, shape ``q.shape``: N m and N.

    ``T_m`` is the tension at the motor and ``T_s`` at the slider; with
    ``mu_t > 0`` the capstan friction of the batch's direction is included.
    """
    if has_capstan(db):
        return compiled.actuation_friction(db, q, T_m, T_s, db.sigma)
    return compiled.actuation_from_tensions(db, q, T_m, T_s)


def act_terms(db: PairedBatch, cols, T_m: Any, T_s: Any, state_ndim: int) -> list[Any]:
    """:func:`act` at paired states given as their five components, unstacked.

    Parameters
    ----------
    db : PairedBatch
        The designs, paired with the leading axis of the components.
    cols : sequence of 5 array_like
        ``(theta_M1, theta_I1, theta_M2, theta_I2, theta_c)``, rad, rad, rad, rad, m;
        arrays of shape ``(N,) + S'`` (or broadcasting to it) or scalars.
    T_m, T_s : array_like or float
        Tensions at the motor and at the slider, N.
    state_ndim : int
        ``1 + len(S')``.

    Returns
    -------
    list
        The compiled function's five outputs as it computes them (tau~_M1, tau~_I1,
        tau~_M2, tau~_I2 in N m, tau_c in N), not broadcast to a common shape: the
        same numbers as ``act(...)[..., i]`` without building the state array or
        stacking the result.
    """
    params = db.param_columns(state_ndim)
    T_m, T_s = np.asarray(T_m, dtype=float), np.asarray(T_s, dtype=float)
    variant = compiled.variant_of(db)
    if has_capstan(db):
        f = compiled._numpy_function(*compiled._key("actuation_friction", variant))
        return f(*cols, T_m, T_s, np.asarray(db.sigma, dtype=float), *params)
    f = compiled._numpy_function(*compiled._key("actuation_from_tensions", variant))
    return f(*cols, T_m, T_s, *params)


@lru_cache(maxsize=8)
def finger1_separates(variant: tuple[bool, bool]) -> bool:
    """Whether finger 1's torques of eq. 1 (no capstan friction) and of the springs ignore finger 2.

    Checked on the symbolic source, once per variant. Callers that need only
    finger 1 may then pass scalars for the other components and skip their arrays.

    Parameters
    ----------
    variant : (bool, bool)
        ``(literal_mp_spring, literal_stopper)``.

    Returns
    -------
    bool
        True when outputs 0 and 1 of :func:`act_terms` (``mu_t = 0``) and of
        :func:`spring_terms` contain none of ``theta_M2``, ``theta_I2``, ``theta_c``.
    """
    other = set(symbolic.Q[2:])
    exprs = [
        *list(symbolic.actuation_from_tensions_exprs())[:2],
        *list(symbolic.passive_torque_exprs(symbolic.Variant(*variant), stopper=False))[:2],
    ]
    return not any(sp.sympify(e).free_symbols & other for e in exprs)


def spring_terms(db: PairedBatch, cols, state_ndim: int) -> list[Any]:
    """:func:`springs` at paired states given as their five components, unstacked.

    Parameters
    ----------
    db : PairedBatch
        The designs.
    cols : sequence of 5 array_like
        The state components, as for :func:`act_terms` (rad, m).
    state_ndim : int
        ``1 + len(S')``.

    Returns
    -------
    list
        The four spring torques (M1, I1, M2, I2), N m, with the joints' Coulomb
        friction when ``tau_f`` is set: the same numbers as ``springs(...)[..., i]``,
        not broadcast to a common shape.
    """
    f = _spring_function(tuple(compiled.variant_of(db)))
    out = f(*cols, *db.param_columns(state_ndim))
    if db.flag("tau_f"):
        tf = db.column("tau_f", state_ndim) * db.sigma
        out = [o + tf * sg for o, sg in zip(out, (-1.0, 1.0, -1.0, 1.0), strict=True)]
    return out


def free_tension(db: PairedBatch, q: np.ndarray, T_m: Any) -> np.ndarray:
    """Slider tension of an unloaded belt (``tau_c = 0``) at paired states, N, shape ``q.shape[:-1]``.

    ``T_m`` without capstan friction; else ``T_m*a_m/a_s`` with the belt
    factors of :func:`tendon_model.compiled.belt_factors`.
    """
    T_m = np.broadcast_to(np.asarray(T_m, dtype=float), q.shape[:-1])
    if not has_capstan(db):
        return T_m.astype(float)
    return compiled.free_belt_tension(db, q, T_m, db.sigma)


@lru_cache(maxsize=8)
def _spring_function(variant: tuple[bool, bool]):
    args = (*symbolic.Q, *symbolic.PARAMS)
    zero = dict.fromkeys(symbolic.DQ, 0)
    src = symbolic.passive_torque_exprs(symbolic.Variant(*variant), stopper=False)
    exprs = [e.xreplace(zero) for e in src]
    return sp.lambdify(args, exprs, modules="numpy", cse=True)


def springs(db: PairedBatch, q: np.ndarray) -> np.ndarray:
    """Extension-spring torques (no stopper, no damping) at paired states, shape ``q.shape[:-1] + (4,)``, N m.

    Order (M1, I1, M2, I2). The stopper's reaction is not included: statics adds
    it as a multiplier ``lambda_s >= 0`` on both joints of a finger.
    """
    f = _spring_function(tuple(compiled.variant_of(db)))
    nd = joint_dim(q)
    params = [db.column(n, nd) for n in symbolic.PARAM_NAMES]
    out = f(*(q[..., i] for i in range(5)), *params)
    shape = q.shape[:-1]
    res = np.stack([np.broadcast_to(np.asarray(o, dtype=float), shape) for o in out], axis=-1)
    if np.any(db._data["tau_f"] != 0):
        # Joint Coulomb friction along the loading path (symbolic.joint_friction_exprs).
        tf = db.column("tau_f", nd)[..., None] * db.sigma
        res = res + np.broadcast_to(tf, res.shape) * np.array([-1.0, 1.0, -1.0, 1.0])
    return res


def slider(db: PairedBatch, q: np.ndarray) -> compiled.SliderState:
    """The slider law (eq. 2-6) at paired states."""
    return compiled.slider_state(db, q)
