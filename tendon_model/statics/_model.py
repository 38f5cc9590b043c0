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
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from .. import compiled, symbolic
from ..design import DesignBatch, GripperDesign
from ..errors import CrawlergripError

__all__ = ["PairedBatch", "as_paired", "act", "springs", "slider", "joint_dim"]


class PairedBatch(DesignBatch):
    """A design batch paired element-wise with states whose first axis is the design axis."""

    __slots__ = ()

    def column(self, name: str, state_ndim: int = 1) -> np.ndarray:
        """Field ``name`` shaped ``(N,) + (1,) * (state_ndim - 1)``.

        The states it meets have shape ``(N,) + S'``, so ``state_ndim = 1 + len(S')``.
        """
        a = self.r_M if name == "r_M" else self._data[name]
        return a.reshape((self._n,) + (1,) * max(state_ndim - 1, 0))

    def take(self, idx: np.ndarray) -> PairedBatch:
        """The sub-batch of designs ``idx`` (int indices or bool mask), unvalidated view."""
        out = object.__new__(PairedBatch)
        data = {k: (v if isinstance(v, bool) else v[idx]) for k, v in self._data.items()}
        object.__setattr__(out, "_data", data)
        n = len(next(v for v in data.values() if not isinstance(v, bool)))
        object.__setattr__(out, "_n", n)
        return out


def as_paired(design: GripperDesign | DesignBatch) -> tuple[PairedBatch, bool]:
    """``(paired batch, single)``: a GripperDesign becomes a batch of one, ``single=True``."""
    if isinstance(design, PairedBatch):
        return design, False
    if isinstance(design, GripperDesign):
        batch, single = DesignBatch.from_designs([design]), True
    elif isinstance(design, DesignBatch):
        batch, single = design, False
    else:
        raise CrawlergripError(
            f"design must be a GripperDesign or a DesignBatch, got {type(design).__name__}"
        )
    out = object.__new__(PairedBatch)
    object.__setattr__(out, "_data", batch._data)
    object.__setattr__(out, "_n", batch._n)
    return out, single


def joint_dim(q: np.ndarray) -> int:
    """``state_ndim`` of a paired state array ``(N,) + S' + (5,)``."""
    return q.ndim - 1


def act(db: PairedBatch, q: np.ndarray, T_m: Any, T_s: Any) -> np.ndarray:
    """Eq. 1 (tendon torques and crawler force) at paired states, shape ``q.shape``: N m and N."""
    return compiled.actuation_from_tensions(db, q, T_m, T_s)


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
    return np.stack([np.broadcast_to(np.asarray(o, dtype=float), shape) for o in out], axis=-1)


def slider(db: PairedBatch, q: np.ndarray) -> compiled.SliderState:
    """The slider law (eq. 2-6) at paired states."""
    return compiled.slider_state(db, q)
