"""The physical bounds of a design and its validation, shared by GripperDesign and DesignBatch.

Every bound carries its reason (:data:`UPPER_BOUNDS`); an error names the
field (with its index in a batch), the bound and the value in SI and, where
that differs, in the mm convention.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import DesignError, UnknownKeyError
from .fields import MM_FIELDS, N_PER_MM_FIELDS, OPTIMIZED

__all__ = ["UPPER_BOUNDS"]


#: Upper bounds (field, bound in SI, unit, why) of a gripper of this kind: a tendon-driven hand
#: whose links are at most 1 m long (``r_I`` is bounded by ``R_I - delta``). They are far above
#: every value the paper or this project uses (the defaults and the Table I box are 5 to 10^5
#: times smaller), so they only catch typos and unit
#: mix-ups (``T_max = 1e308``, ``K`` in N/m given as N/mm) before they overflow the statics
#: or make a simulation meaningless.
UPPER_BOUNDS: tuple[tuple[str, float, str, str], ...] = (
    ("R_I", 0.1, "m", "a moment arm of a finger at most 1 m long"),
    ("R_M", 0.1, "m", "a moment arm of a finger at most 1 m long"),
    ("delta", 0.01, "m", "a tendon at most 10 mm thick"),
    ("x_max", 0.5, "m", "a slider stroke no longer than a finger"),
    ("link_thickness", 0.2, "m", "a link at most 200 mm thick"),
    ("k_s", 1e6, "N/m", "1000 N/mm: stiffer would need 20 kN to move the slider 20 mm"),
    ("T_pt", 1e4, "N", "10 kN, the pull of a strong tendon drive"),
    ("T_max", 1e4, "N", "10 kN: more than the breaking load of a 2 mm steel cable"),
    ("F_sl", 1e4, "N", "10 kN, no more than the tendon can pull"),
    ("k_e", 100.0, "N m/rad", "a finger's extension spring, not a door closer"),
    ("theta_e_ofs", 2 * math.pi, "rad", "a spring pre-wound at most one turn"),
    ("K", 1e9, "N/m", "10^6 N/mm, stiffer than a 10 mm steel rod a metre long"),
    ("K_stop", 1e6, "N m/rad", "a stopper of a finger joint"),
    ("K_damp", 100.0, "N m s/rad", "joint damping that lets a finger move at all"),
    ("tau_f", 100.0, "N m", "a joint friction a 10 kN tendon on a 10 mm arm could overcome"),
)


def _check_keys(keys: Iterable[str], names: Sequence[str]) -> None:
    """Refuse a key that is not a design field and a missing optimized parameter, naming it."""
    keys = list(keys)
    for k in keys:
        if k not in names:
            raise UnknownKeyError("design field", k, names)
    missing = [k for k in OPTIMIZED if k not in keys]
    if missing:
        raise DesignError(missing[0], None, "is required (one of the 8 optimized parameters)", missing=True)


def _physical_rules(p: Mapping[str, Any]) -> Iterator[tuple[str, Any, Any, str]]:
    """Yield (field, value array, ok mask, bound text) for every physical rule."""
    pos = lambda name: (name, p[name], p[name] > 0, f"{name} > 0")  # noqa: E731
    for name in (
        "l_D",
        "l_P",
        "l_M",
        "r_I",
        "R_I",
        "R_M",
        "k_s",
        "delta",
        "T_max",
        "x_max",
        "link_thickness",
        "tip_radius",
        "K",
    ):
        yield pos(name)
    for name in ("T_pt", "k_e", "theta_e_ofs", "K_stop", "K_damp", "mu_t", "F_sl", "tau_f"):
        yield name, p[name], p[name] >= 0, f"{name} >= 0"
    yield "mu_t", p["mu_t"], p["mu_t"] <= 2.0, "mu_t <= 2 (a capstan coefficient, not a brake)"
    for name in ("l_D", "l_P", "l_M"):
        yield name, p[name], p[name] <= 1.0, f"{name} <= 1 m (a hand, not a crane)"
    for name, hi, unit, why in UPPER_BOUNDS:
        yield name, p[name], p[name] <= hi, f"{name} <= {hi:g} {unit} ({why})"
    yield (
        "theta_ofs",
        p["theta_ofs"],
        (p["theta_ofs"] > 0) & (p["theta_ofs"] < np.pi),
        "0 < theta_ofs < pi rad",
    )
    yield (
        "theta_M_max",
        p["theta_M_max"],
        (p["theta_M_max"] > 0) & (p["theta_M_max"] <= p["theta_ofs"] + np.pi / 2),
        "0 < theta_M_max <= theta_ofs + pi/2 rad (the PP lies along the palm there)",
    )
    yield (
        "theta_I_max",
        p["theta_I_max"],
        (p["theta_I_max"] > p["theta_ofs"]) & (p["theta_I_max"] < np.pi),
        "theta_ofs < theta_I_max < pi rad (the IP starts at theta_ofs)",
    )
    # The paper's own optimum sits at R_I - r_I = delta and r_M = R_M - delta by
    # definition, so the margin is inclusive (a small tolerance absorbs rounding).
    tol = 1e-12
    yield (
        "r_I",
        p["r_I"],
        p["r_I"] <= p["R_I"] - p["delta"] + tol,
        "r_I <= R_I - delta (pulley must clear the direct run)",
    )
    yield ("R_M", p["R_M"], p["R_M"] - p["delta"] > 0, "R_M > delta (so r_M = R_M - delta > 0)")
    yield ("tip_radius", p["tip_radius"], p["tip_radius"] <= p["l_D"] / 2, "tip_radius <= l_D / 2")


def _validate(p: Mapping[str, Any], index: np.ndarray | None, numeric: Sequence[str]) -> None:
    """Raise :class:`~tendon_model.errors.DesignError` for the first field of ``p`` out of bounds.

    ``p`` maps field names to SI values (floats, or arrays of a batch whose
    entry ``i`` is design ``index[i]``); ``numeric`` are the numeric fields in
    the order they are checked for being finite, before the physical rules.
    """
    for name in numeric:
        v = np.asarray(p[name], dtype=float)
        bad = ~np.isfinite(v)
        if np.any(bad):
            _raise(name, v, bad, "must be finite", index)
    for name, value, ok, bound in _physical_rules(p):
        ok = np.asarray(ok)
        if not np.all(ok):
            _raise(name, np.asarray(value, dtype=float), ~ok, _with_numbers(bound, p, ~ok), index)


def _with_numbers(bound: str, p: Mapping[str, Any], bad: np.ndarray) -> str:
    if bound.startswith("r_I <= R_I - delta"):
        R = np.asarray(p["R_I"], dtype=float)
        d = np.asarray(p["delta"], dtype=float)
        i = np.flatnonzero(np.atleast_1d(bad))[0] if np.ndim(bad) else None
        lim = np.atleast_1d(R - d)[i] if i is not None else float(R - d)
        return f"{bound} = {float(lim):.6g} m ({float(lim) * 1e3:.6g} mm)"
    return bound


def _shown(name: str, v: float) -> str:
    """A value as the error shows it: SI, plus the mm convention where that differs."""
    if name in MM_FIELDS and np.isfinite(v):
        return f"{v:.6g} m ({v * 1e3:.6g} mm)"
    if name in N_PER_MM_FIELDS and np.isfinite(v):
        return f"{v:.6g} N/m ({v * 1e-3:.6g} N/mm)"
    return repr(v)


def _raise(name: str, v: np.ndarray, bad: np.ndarray, bound: str, index: np.ndarray | None) -> None:
    if v.ndim == 0:
        raise DesignError(name, float(v), bound, shown=_shown(name, float(v)))
    i = int(np.flatnonzero(np.broadcast_to(bad, v.shape))[0])
    label = f"{name}[{i}]" if index is None else f"{name}[{int(index[i])}]"
    raise DesignError(label, float(v[i]), bound, shown=_shown(name, float(v[i])))
