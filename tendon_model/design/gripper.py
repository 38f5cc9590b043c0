"""One design: :class:`GripperDesign`, a frozen dataclass in SI units, and its files.

A design file (``.toml`` or ``.json``) holds the fields in the mm convention
(:mod:`tendon_model.design.fields`) or in SI; :func:`save_design`,
:func:`load_design`, :func:`design_from_table`, :func:`named_design`.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DesignError, InputFileError, UnknownKeyError
from .fields import _BOOL_FIELDS, FRICTION_FIELDS, OPTIMIZED, _from_mm_dict, _kind, _to_mm_dict
from .rules import UPPER_BOUNDS, _check_keys, _validate
from .space import DESIGN_SPACE

__all__ = [
    "GripperDesign",
    "load_design",
    "design_from_table",
    "save_design",
    "named_design",
    "NAMED_DESIGNS",
]


@dataclass(frozen=True)
class GripperDesign:
    """One gripper design, SI units.

    The first eight fields are the paper's optimized parameters (eq. 1); the
    rest are constants with the paper's values or this project's defaults
    (see ``docs/model.md``). Both fingers share all parameters.

    Parameters
    ----------
    l_D : float
        Distal phalanx (DP) length, m.
    l_P : float
        Proximal phalanx (PP) length, m.
    l_M : float
        Distance between the two MP joints, m.
    r_I : float
        IP pulley radius, m. Must satisfy ``r_I <= R_I - delta``.
    R_I : float
        IP moment arm of the direct tendon run at full extension, m.
    R_M : float
        MP moment arm of the direct tendon run at full extension, m. The MP
        pulley radius is ``r_M = R_M - delta``.
    k_s : float
        Slider spring rate, N/m.
    T_pt : float
        Slider spring pretension, N.
    delta : float
        Margin between pulley and direct run (tendon thickness), m.
    k_e : float
        Extension spring rate of MP and IP joints, N m/rad.
    theta_e_ofs : float
        Extension spring pretension angle, rad.
    theta_ofs : float
        Finger attach angle: the DP is parallel when ``theta_M + theta_I = theta_ofs``, rad.
    T_max : float
        Maximum motor-side tendon tension, N.
    x_max : float
        Slider stroke, m (not given by the paper; see docs/model.md).
    link_thickness : float
        Thickness of PP and DP links, m.
    tip_radius : float
        Radius of the crawler belt around the DP tip, m.
    theta_M_max : float
        Largest MP flexion the mechanism allows, rad (default 150 degrees): the
        parallel DPs of Table I designs meet at about 126-152 degrees, and past
        150 degrees a PP sweeps into the palm's body. The MP also has its hard
        stop at ``theta_M = 0``. Simulator and statics use the same range.
    theta_I_max : float
        Largest IP flexion, rad (default 170 degrees, where the DP meets its own
        PP). The IP starts at ``theta_ofs``, so it must exceed ``theta_ofs``.
    K : float
        Imaginary stiff compliance between tendon and slider (paper's K), N/m.
    K_stop : float
        Stiff gain of the parallel-link stopper (paper's K'), N m/rad.
    K_damp : float
        Joint damping gain (paper's K''), N m s/rad.
    mu_t : float
        Capstan friction coefficient of the tendon on its routing points and
        pulleys, dimensionless (default 0: frictionless, the paper's model). The
        tension falls by ``exp(-mu_t*phi)`` across a wrap ``phi`` in the
        direction opposing the tendon's sliding (docs/model.md, "Transmission friction").
    F_sl : float
        Coulomb friction force of the slider on its guide, N (default 0).
    tau_f : float
        Coulomb friction torque of each finger joint, N m (default 0).
    literal_mp_spring : bool
        Use the MP spring term as printed, ``-k_e*(theta_M + theta_ofs)``,
        instead of ``-k_e*(theta_M + theta_e_ofs)``.
    literal_stopper : bool
        Use the stopper branch as printed, ``+K'*(theta_I - theta~_I)``,
        which pushes *away* from the stop, instead of the physical
        ``-K'*(theta_I - theta~_I)``.
    """

    l_D: float
    l_P: float
    l_M: float
    r_I: float
    R_I: float
    R_M: float
    k_s: float
    T_pt: float
    delta: float = 1e-3
    k_e: float = 0.1
    theta_e_ofs: float = math.pi / 6
    theta_ofs: float = 2 * math.pi / 3
    T_max: float = 100.0
    x_max: float = 0.020
    link_thickness: float = 0.016
    tip_radius: float = 0.008
    theta_M_max: float = 5 * math.pi / 6
    theta_I_max: float = 17 * math.pi / 18
    K: float = 1.0e5
    K_stop: float = 50.0
    K_damp: float = 0.002
    mu_t: float = 0.0
    F_sl: float = 0.0
    tau_f: float = 0.0
    literal_mp_spring: bool = False
    literal_stopper: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in _BOOL_FIELDS:
                if not isinstance(v, (bool, np.bool_)):
                    raise DesignError(f.name, v, "must be a bool")
                object.__setattr__(self, f.name, bool(v))
                continue
            if isinstance(v, (bool, np.bool_)):  # float(True) would pass silently as 1.0
                raise DesignError(f.name, v, "must be a real number")
            if isinstance(v, (str, bytes)):  # float("70") would pass silently as 70 m
                raise DesignError(f.name, v, "must be a real number, not a string")
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise DesignError(f.name, v, "must be a real number") from None
            object.__setattr__(self, f.name, fv)
        _validate(self.__dict__, index=None, numeric=_NUMERIC)

    # -- derived quantities -------------------------------------------------
    @property
    def r_M(self) -> float:
        """MP pulley radius ``R_M - delta``, m."""
        return self.R_M - self.delta

    @property
    def has_friction(self) -> bool:
        """True when any of :data:`FRICTION_FIELDS` is non-zero."""
        return any(getattr(self, n) != 0.0 for n in FRICTION_FIELDS)

    # -- constructors ---------------------------------------------------------
    @classmethod
    def paper_optimum(cls, **overrides: Any) -> GripperDesign:
        """The best design of the paper's 2000-trial TPE study (Ko 2020, Table I).

        Keyword overrides (SI) replace fields, e.g. ``x_max=0.015``.
        """
        base = dict(l_D=0.074, l_P=0.092, l_M=0.080, r_I=0.007, R_I=0.008, R_M=0.020, k_s=3100.0, T_pt=24.0)
        return cls.from_dict({**base, **overrides})

    @classmethod
    def from_mm(cls, **kw: Any) -> GripperDesign:
        """Build a design from values in the mm convention.

        Lengths in mm, ``k_s`` and ``K`` in N/mm, everything else in SI.
        Missing constants take their defaults; unknown keys raise.
        """
        return cls.from_dict(_from_mm_dict(kw))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> GripperDesign:
        """Build a design from a mapping of field names to SI values; unknown keys raise."""
        _check_keys(d, [f.name for f in fields(cls)])
        return cls(**dict(d))

    @classmethod
    def from_vector(cls, x: Sequence[float], **constants: Any) -> GripperDesign:
        """Build a design from the 8-vector of eq. 1 (SI) plus optional constants."""
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.shape != (8,):
            raise DesignError("x", x.shape, "must have 8 entries (l_D, l_P, l_M, r_I, R_I, R_M, k_s, T_pt)")
        return cls.from_dict({**dict(zip(OPTIMIZED, x.tolist(), strict=True)), **constants})

    # -- conversions ------------------------------------------------------------
    def to_vector(self) -> np.ndarray:
        """The 8-vector of eq. 1 in SI units, shape (8,)."""
        return np.array([getattr(self, k) for k in OPTIMIZED], dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """All fields as a dict of SI values."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def to_mm(self) -> dict[str, Any]:
        """All fields in the mm convention (lengths mm, ``k_s``/``K`` N/mm)."""
        return _to_mm_dict(self.to_dict())

    def replace(self, **changes: Any) -> GripperDesign:
        """A copy with some fields changed (SI), validated again."""
        return dataclasses.replace(self, **changes)

    def in_design_space(self) -> bool:
        """True when the 8 optimized parameters lie inside the paper's Table I bounds."""
        return DESIGN_SPACE.contains(self)

    def save(self, path: str | Path) -> None:
        """Write the design to a ``.toml`` or ``.json`` file (mm convention)."""
        save_design(self, path)

    @classmethod
    def load(cls, path: str | Path) -> GripperDesign:
        """Read a design written by :meth:`save` (or by hand)."""
        return load_design(path)


# files


def save_design(design: GripperDesign, path: str | Path) -> None:
    """Write a design to ``path`` (``.toml`` or ``.json``) in the mm convention.

    The file is written to a temporary name and renamed, so it is never left
    half-written.
    """
    path = Path(path)
    body = {"units": "mm", "design": design.to_mm()}
    if path.suffix.lower() == ".json":
        text = json.dumps(body, indent=2) + "\n"
    elif path.suffix.lower() == ".toml":
        import tomli_w

        text = tomli_w.dumps(body)
    else:
        raise UnknownKeyError("design file suffix", path.suffix, [".toml", ".json"])
    from ..io import atomic_write_text

    atomic_write_text(path, text)


def load_design(path: str | Path) -> GripperDesign:
    """Read a design file (``.toml`` or ``.json``).

    The file holds a table ``design`` of field values and a top-level
    ``units`` key, ``"mm"`` (mm convention) or ``"SI"``. A flat file without
    a ``design`` table is read as the table itself, in mm unless it says
    ``units = "SI"``. Unknown keys raise :class:`~tendon_model.errors.UnknownKeyError`.

    The suffix, the file type (a regular file, not a FIFO or a device) and
    the size (at most :data:`tendon_model.io.MAX_INPUT_BYTES`, 1 MB) are
    checked before the file is read (:func:`tendon_model.io.read_input_file`).
    Numeric fields must be real numbers (an integer or a float, not a bool,
    a string or null); the two model-variant flags must be booleans.

    Raises
    ------
    FileNotFoundError
        No such file.
    InputFileError
        Not a regular file, too large, not UTF-8, not valid JSON/TOML, or
        nested too deeply (one line naming the file).
    DesignError, UnknownKeyError
        A value or key that is not a valid design (one line naming the field).
    """
    from ..io import parse_data_file, read_input_file

    path = Path(path)
    raw = read_input_file(path, "design file", (".toml", ".json"))
    data = parse_data_file(raw, path, "design file")
    if not isinstance(data, dict):
        raise InputFileError("design file", path, f"must hold a table of design fields, not {_kind(data)}")
    units = data.get("units", "mm")
    if not isinstance(units, str) or units not in ("mm", "SI"):
        raise UnknownKeyError("units", units, ["mm", "SI"])
    if "design" in data:
        extra = [k for k in data if k not in ("units", "design")]
        if extra:
            raise UnknownKeyError("top-level key", extra[0], ["units", "design"])
        d = data["design"]
        if not isinstance(d, dict):
            raise InputFileError(
                "design file", path, f"must hold 'design' as a table of fields, not {_kind(d)}"
            )
    else:
        d = {k: v for k, v in data.items() if k != "units"}
    return design_from_table(d, units)


def design_from_table(d: Mapping[str, Any], units: str = "mm") -> GripperDesign:
    """A design from a table of parsed file values (mm convention or SI), values checked for type first.

    Parameters
    ----------
    d : mapping
        Field name -> value as a JSON/TOML parser gives it.
    units : {"mm", "SI"}
        Convention of the values (``"mm"``: lengths mm, ``k_s``/``K`` N/mm).

    Returns
    -------
    GripperDesign

    Raises
    ------
    DesignError
        A numeric field that is not a real number (a bool, a string, null, a
        list or a table) or an integer too large for a float, or a flag that
        is not a boolean; then every bound of :class:`GripperDesign`.
    UnknownKeyError
        An unknown field.
    """
    if units not in ("mm", "SI"):
        raise UnknownKeyError("units", units, ["mm", "SI"])
    names = [f.name for f in fields(GripperDesign)]
    for k, v in d.items():
        if k not in names:
            raise UnknownKeyError("design field", k, names)
        if k in _BOOL_FIELDS:
            if not isinstance(v, bool):
                raise DesignError(k, v, f"must be true or false, not {_kind(v)}", shown=_short(v))
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise DesignError(k, v, f"must be a real number, not {_kind(v)}", shown=_short(v))
        try:
            float(v)
        except OverflowError:
            raise DesignError(
                k, v, "must be a real number that fits a float (|x| < 1.8e308)", shown=_short(v)
            ) from None
    return GripperDesign.from_dict(_from_mm_dict(d) if units == "mm" else dict(d))


def _short(v: Any) -> str:
    """``repr(v)``, cut to 40 characters (a value from a file can be a megabyte long)."""
    if isinstance(v, int) and abs(v) >= 10**30:
        return f"an integer of about {int(abs(v).bit_length() * 0.30103) + 1} digits"
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


#: Reference designs by name, each citing its source.
NAMED_DESIGNS: dict[str, str] = {
    "paper": "Ko, IEEE RA-L 2020, Table I: best of 2000 TPE trials",
}


def named_design(name_or_path: str | Path) -> GripperDesign:
    """A named reference design (``"paper"``) or a design file path."""
    s = str(name_or_path)
    if s == "paper":
        return GripperDesign.paper_optimum()
    p = Path(s)
    if p.suffix.lower() in (".toml", ".json") or p.exists():
        return load_design(p)
    raise UnknownKeyError("design", s, [*NAMED_DESIGNS, "<file>.toml", "<file>.json"])


GripperDesign.__doc__ = (GripperDesign.__doc__ or "") + (
    "\n    Bounds\n    ------\n    Every length, stiffness and force is > 0 (or >= 0 where 0 means "
    "none), finite, and at most\n    the bound of :data:`UPPER_BOUNDS`, which gives its reason: "
    + "; ".join(f"``{n} <= {hi:g} {u}`` ({why})" for n, hi, u, why in UPPER_BOUNDS)
    + "; ``l_D``, ``l_P``, ``l_M`` <= 1 m; ``mu_t`` <= 2.\n"
)


#: The numeric fields, in declaration order (every field but the two model-variant flags).
_NUMERIC: tuple[str, ...] = tuple(f.name for f in fields(GripperDesign) if f.name not in _BOOL_FIELDS)
