"""The design's field groups and the mm convention of design files and :meth:`GripperDesign.from_mm`.

The "mm convention" writes lengths in mm and linear stiffnesses in N/mm;
forces stay in N, torsional stiffnesses in N m/rad and angles in rad. SI
inside everything else.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import DesignError

__all__ = ["OPTIMIZED", "MM_FIELDS", "N_PER_MM_FIELDS", "FRICTION_FIELDS"]

#: The eight optimized parameters, in the order of the paper's eq. 1.
OPTIMIZED: tuple[str, ...] = ("l_D", "l_P", "l_M", "r_I", "R_I", "R_M", "k_s", "T_pt")

#: Fields written in mm in the mm convention (SI: m).
MM_FIELDS: frozenset[str] = frozenset(
    {"l_D", "l_P", "l_M", "r_I", "R_I", "R_M", "delta", "x_max", "link_thickness", "tip_radius"}
)
#: Fields written in N/mm in the mm convention (SI: N/m).
N_PER_MM_FIELDS: frozenset[str] = frozenset({"k_s", "K"})

_BOOL_FIELDS: frozenset[str] = frozenset({"literal_mp_spring", "literal_stopper"})

#: The transmission-friction constants (default 0): capstan coefficient (1), slider (N), joints (N m).
FRICTION_FIELDS: tuple[str, ...] = ("mu_t", "F_sl", "tau_f")


def _to_mm_dict(d: Mapping[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in d.items():
        if k in MM_FIELDS:
            out[k] = v * 1e3
        elif k in N_PER_MM_FIELDS:
            out[k] = v * 1e-3
        else:
            out[k] = v
    return out


def _from_mm_dict(d: Mapping[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in d.items():
        if k in MM_FIELDS or k in N_PER_MM_FIELDS:
            if isinstance(v, (str, bytes, bool, np.bool_)):
                raise DesignError(k, v, f"must be a real number, not {_kind(v)}")
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise DesignError(k, v, "must be a real number") from None
            out[k] = v * 1e-3 if k in MM_FIELDS else v * 1e3
        else:
            out[k] = v
    return out


def _kind(v: Any) -> str:
    """How a parsed value is named in errors: ``a list``, ``a string``, ``null``, ..."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, (int, float)):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, list):
        return "a list"
    if isinstance(v, dict):
        return "a table"
    return f"a {type(v).__name__}"
