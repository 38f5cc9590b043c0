"""Design parameters of the crawler gripper, their bounds and their validation.

A design is a :class:`GripperDesign`: a frozen dataclass in SI units holding
the eight optimized parameters of the paper (the vector of its eq. 1, in that
order) and the constants that the paper fixes or leaves open. N designs at
once are a :class:`DesignBatch`, a struct of arrays with the same field names,
which every vectorized function accepts wherever it accepts one design.

The paper's search box (its Table I) is :data:`DESIGN_SPACE`. Designs outside
it but physically meaningful are allowed; :meth:`GripperDesign.in_design_space`
tells whether a design lies inside it.

Units: SI everywhere (m, N, N/m, N m/rad, rad). The "mm convention" used by
:meth:`GripperDesign.from_mm`, :meth:`GripperDesign.to_mm` and design files
writes lengths in mm and linear stiffnesses in N/mm; forces stay in N,
torsional stiffnesses in N m/rad and angles in rad.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ArgumentError, DesignError, InputFileError, UnknownKeyError

__all__ = [
    "OPTIMIZED",
    "GripperDesign",
    "DesignBatch",
    "DesignSpace",
    "DESIGN_SPACE",
    "MM_FIELDS",
    "N_PER_MM_FIELDS",
    "load_design",
    "design_from_table",
    "save_design",
    "named_design",
    "NAMED_DESIGNS",
    "FRICTION_FIELDS",
    "UPPER_BOUNDS",
]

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
        _validate(self.__dict__, index=None)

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
        names = [f.name for f in fields(cls)]
        for k in d:
            if k not in names:
                raise UnknownKeyError("design field", k, names)
        missing = [k for k in OPTIMIZED if k not in d]
        if missing:
            raise DesignError(
                missing[0], None, "is required (one of the 8 optimized parameters)", missing=True
            )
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


# validation shared by GripperDesign and DesignBatch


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


def _validate(p: Mapping[str, Any], index: np.ndarray | None) -> None:
    for f in fields(GripperDesign):
        if f.name in _BOOL_FIELDS:
            continue
        v = np.asarray(p[f.name], dtype=float)
        bad = ~np.isfinite(v)
        if np.any(bad):
            _raise(f.name, v, bad, "must be finite", index)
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


# mm convention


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
    from .io import atomic_write_text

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
    from .io import parse_data_file, read_input_file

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


# the paper's search box


@dataclass(frozen=True)
class DesignSpace:
    """The box of the 8 optimized parameters (SI), with the dependent bound on ``r_I``.

    Attributes
    ----------
    names : tuple of str
        Parameter names in eq. 1 order.
    units : tuple of str
        SI unit of each parameter.
    lower, upper : numpy.ndarray
        Static bounds, shape (8,), SI. ``upper`` of ``r_I`` is its loosest value
        ``R_I_max - delta``; the real bound is ``R_I - delta``.
    delta : float
        The margin used by the dependent bound, m.
    """

    names: tuple[str, ...] = OPTIMIZED
    units: tuple[str, ...] = ("m", "m", "m", "m", "m", "m", "N/m", "N")
    lower: np.ndarray = field(
        default_factory=lambda: np.array([0.040, 0.060, 0.040, 0.004, 0.008, 0.010, 20.0, 0.1])
    )
    upper: np.ndarray = field(
        default_factory=lambda: np.array([0.080, 0.120, 0.080, 0.011, 0.012, 0.020, 5000.0, 50.0])
    )
    delta: float = 1e-3

    @property
    def dim(self) -> int:
        """Number of parameters (8)."""
        return len(self.names)

    def bounds_mm(self) -> list[tuple[str, float, float, str]]:
        """Rows (name, lower, upper, unit) in the mm convention, for tables."""
        rows = []
        for n, lo, hi in zip(self.names, self.lower, self.upper, strict=True):
            s = 1e3 if n in MM_FIELDS else (1e-3 if n in N_PER_MM_FIELDS else 1.0)
            u = "mm" if n in MM_FIELDS else ("N/mm" if n in N_PER_MM_FIELDS else "N")
            rows.append((n, lo * s, hi * s, u))
        return rows

    def r_I_upper(self, R_I: np.ndarray | float) -> np.ndarray | float:
        """The dependent upper bound of ``r_I``: ``R_I - delta``, m."""
        return R_I - self.delta

    def from_unit(self, U: np.ndarray) -> np.ndarray:
        """Map points of the unit cube to feasible design vectors.

        Parameters
        ----------
        U : array_like, shape (N, 8)
            Points in [0, 1]^8, columns in eq. 1 order.

        Returns
        -------
        numpy.ndarray, shape (N, 8)
            SI design vectors inside the box, always with ``r_I <= R_I - delta``:
            column 3 of ``U`` is read as a fraction of ``r_I``'s dependent range.
        """
        U = np.asarray(U, dtype=float)
        if U.ndim != 2 or U.shape[1] != self.dim:
            raise ArgumentError("U", U.shape, f"must have shape (N, {self.dim})")
        if not np.all(np.isfinite(U)) or np.any(U < 0) or np.any(U > 1):
            raise ArgumentError("U", "out of range", "every entry must be finite and in [0, 1]")
        X = self.lower + U * (self.upper - self.lower)
        hi = self.r_I_upper(X[:, 4])
        X[:, 3] = self.lower[3] + U[:, 3] * (hi - self.lower[3])
        return X

    def to_unit(self, X: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`from_unit` for design vectors inside the space, shape (N, 8)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        U = (X - self.lower) / (self.upper - self.lower)
        hi = self.r_I_upper(X[:, 4])
        U[:, 3] = (X[:, 3] - self.lower[3]) / (hi - self.lower[3])
        return U

    def sample(self, n: int, seed: int | np.random.Generator = 0, method: str = "sobol") -> np.ndarray:
        """Draw ``n`` feasible design vectors (N, 8), seeded; ``n`` is an integer >= 1.

        ``method`` is ``"sobol"`` (scrambled, SciPy's QMC), ``"lhs"`` (Latin
        hypercube) or ``"random"`` (uniform).
        """
        from scipy.stats import qmc

        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ArgumentError("n", n, "must be an integer >= 1 (designs to draw)")
        if isinstance(seed, (bool, np.bool_)):
            raise ArgumentError("seed", seed, "must be an integer >= 0 or a numpy Generator")
        if method == "sobol":
            U = qmc.Sobol(self.dim, scramble=True, seed=seed).random(n)
        elif method == "lhs":
            U = qmc.LatinHypercube(self.dim, seed=seed).random(n)
        elif method == "random":
            U = np.random.default_rng(seed).random((n, self.dim))
        else:
            raise UnknownKeyError("sampling method", method, ["sobol", "lhs", "random"])
        return self.from_unit(U)

    def around(
        self, design: GripperDesign, n: int, spread: float = 0.05, seed: int | np.random.Generator = 0
    ) -> np.ndarray:
        """``n`` feasible design vectors (N, 8) near ``design``, seeded; the first is ``design`` itself.

        The others take normal steps of standard deviation ``spread`` (a fraction
        of each parameter's range) in the unit box, clipped to it: the
        neighbourhood an optimizer's best designs live in, for checking that a
        result holds near an optimum and not only at it.
        """
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise ArgumentError("n", n, "n >= 1 (an integer)")
        if not (math.isfinite(spread) and spread >= 0):
            raise ArgumentError("spread", spread, "spread >= 0")
        u0 = self.to_unit(design.to_vector()[None, :])[0]
        rng = np.random.default_rng(seed)
        U = np.clip(u0 + spread * rng.standard_normal((int(n), u0.size)), 0.0, 1.0)
        U[0] = u0
        return self.from_unit(U)

    def violations(self, design: GripperDesign) -> list[str]:
        """Readable list of the Table I bounds a design violates (empty when inside)."""
        x = design.to_vector()
        out = []
        for n, v, lo, hi in zip(self.names, x, self.lower, self.upper, strict=True):
            if n == "r_I":
                hi = self.r_I_upper(design.R_I)
            if v < lo - 1e-12 or v > hi + 1e-12:
                scale, unit = (
                    (1e3, "mm") if n in MM_FIELDS else ((1e-3, "N/mm") if n in N_PER_MM_FIELDS else (1, "N"))
                )
                out.append(f"{n}={v * scale:.6g} {unit} outside [{lo * scale:.6g}, {hi * scale:.6g}] {unit}")
        return out

    def contains(self, design: GripperDesign) -> bool:
        """True when the design's 8 parameters are inside the box."""
        return not self.violations(design)


#: The paper's Table I search box.
DESIGN_SPACE = DesignSpace()

GripperDesign.__doc__ = (GripperDesign.__doc__ or "") + (
    "\n    Bounds\n    ------\n    Every length, stiffness and force is > 0 (or >= 0 where 0 means "
    "none), finite, and at most\n    the bound of :data:`UPPER_BOUNDS`, which gives its reason: "
    + "; ".join(f"``{n} <= {hi:g} {u}`` ({why})" for n, hi, u, why in UPPER_BOUNDS)
    + "; ``l_D``, ``l_P``, ``l_M`` <= 1 m; ``mu_t`` <= 2.\n"
)


# many designs


class DesignBatch:
    """N designs as a struct of arrays with :class:`GripperDesign`'s field names.

    Each numeric field is a float array of shape (N,); the model-variant flags
    (``literal_mp_spring``, ``literal_stopper``) are one bool for the whole
    batch. ``batch[i]`` is a :class:`GripperDesign`; ``len(batch)`` is N.
    Every field is validated on construction, and an error names the index.

    Vectorized functions broadcast a batch against states with
    :meth:`column`: a field of shape (N, 1, ..., 1) so that an array of M
    states gives results of shape (N, M).
    """

    __slots__ = ("_data", "_n")

    def __init__(self, **arrays: Any):
        names = [f.name for f in fields(GripperDesign)]
        for k in arrays:
            if k not in names:
                raise UnknownKeyError("design field", k, names)
        missing = [k for k in OPTIMIZED if k not in arrays]
        if missing:
            raise DesignError(
                missing[0], None, "is required (one of the 8 optimized parameters)", missing=True
            )
        n = None
        for k in OPTIMIZED:
            a = np.asarray(arrays[k], dtype=float)
            if a.ndim != 1:
                raise DesignError(k, a.shape, "must be a 1-D array of N values")
            n = a.shape[0] if n is None else n
            if a.shape[0] != n:
                raise DesignError(k, a.shape, f"must have length N = {n}")
        data: dict[str, Any] = {}
        for f in fields(GripperDesign):
            if f.name in _BOOL_FIELDS:
                v = arrays.get(f.name, f.default)
                if not isinstance(v, (bool, np.bool_)):
                    raise DesignError(f.name, v, "must be one bool for the whole batch")
                data[f.name] = bool(v)
                continue
            v = arrays.get(f.name, f.default)
            try:
                a = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
            except (TypeError, ValueError):
                raise DesignError(f.name, v, f"must be a number or an array of length N = {n}") from None
            a.setflags(write=False)
            data[f.name] = a
        _validate(data, index=np.arange(n))
        self._data = data
        self._n = n

    def __getattr__(self, name: str) -> Any:
        # Private and dunder names never come from the field table: pickle and
        # copy probe for e.g. __setstate__ before _data exists, and looking up
        # _data here would recurse.
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self._data[name]
        except KeyError:
            raise AttributeError(name) from None

    def __getstate__(self) -> dict[str, Any]:
        return {"data": self._data, "n": self._n}

    def __setstate__(self, state: Mapping[str, Any]) -> None:
        data = dict(state["data"])
        for v in data.values():
            if isinstance(v, np.ndarray):
                v.setflags(write=False)
        self._data = data
        self._n = int(state["n"])

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i: int) -> GripperDesign:
        if not -self._n <= i < self._n:
            raise IndexError(f"design index {i} out of range for a batch of {self._n}")
        return GripperDesign(**{k: (v if k in _BOOL_FIELDS else float(v[i])) for k, v in self._data.items()})

    def __iter__(self) -> Iterator[GripperDesign]:
        return (self[i] for i in range(self._n))

    def __repr__(self) -> str:
        return f"DesignBatch(N={self._n})"

    @property
    def r_M(self) -> np.ndarray:
        """MP pulley radii ``R_M - delta``, m, shape (N,)."""
        return self._data["R_M"] - self._data["delta"]

    def column(self, name: str, state_ndim: int = 1) -> np.ndarray:
        """Field ``name`` shaped (N,) + (1,) * state_ndim for broadcasting against states."""
        a = self.r_M if name == "r_M" else self._data[name]
        return a.reshape((self._n,) + (1,) * state_ndim)

    @classmethod
    def from_designs(cls, designs: Iterable[GripperDesign]) -> DesignBatch:
        """Stack designs into a batch; they must share the model-variant flags."""
        designs = list(designs)
        if not designs:
            raise ArgumentError("designs", 0, "must hold at least one design")
        out: dict[str, Any] = {}
        for f in fields(GripperDesign):
            vals = [getattr(d, f.name) for d in designs]
            if f.name in _BOOL_FIELDS:
                if len(set(vals)) > 1:
                    raise DesignError(f.name, vals, "must be the same for every design in a batch")
                out[f.name] = vals[0]
            else:
                out[f.name] = np.array(vals, dtype=float)
        return cls(**out)

    @classmethod
    def from_vectors(cls, X: np.ndarray, **constants: Any) -> DesignBatch:
        """Build a batch from an (N, 8) array of eq. 1 vectors (SI) plus constants."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != 8:
            raise ArgumentError("X", X.shape, "must have shape (N, 8)")
        return cls(**{k: X[:, i] for i, k in enumerate(OPTIMIZED)}, **constants)

    def to_vectors(self) -> np.ndarray:
        """The (N, 8) array of eq. 1 vectors, SI."""
        return np.stack([self._data[k] for k in OPTIMIZED], axis=1)

    def to_dict(self) -> dict[str, Any]:
        """Fields as a dict of arrays (and the two bool flags)."""
        return dict(self._data)
