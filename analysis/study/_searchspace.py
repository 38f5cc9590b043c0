"""A study's search space as data: any :class:`~tendon_model.design.GripperDesign` field, searched or fixed.

A :class:`SearchSpace` lists, per design field, either bounds and a scale
(``linear`` or ``log``) or a fixed value; every field it does not name comes
from the study's *base design* (``optimize(base_design=...)``, ``crawlergrip
optimize --base-design``; default the paper's Table I optimum). The default
space, :func:`default_space`, is the paper's Table I: the eight parameters with
the bounds of :data:`tendon_model.design.DESIGN_SPACE`, linear, the file
``analysis/study/spaces/table1.toml``.

Space files (TOML or JSON) are in the mm convention of design files (lengths
mm, ``k_s`` and ``K`` N/mm, forces N, angles rad)::

    units = "mm"
    [search]
    l_D = { low = 40.0, high = 80.0 }
    k_s = { low = 0.02, high = 5.0, scale = "log" }
    [fixed]
    x_max = 15.0

Derived bounds
--------------
Two fields have an upper bound that moves with another field
(:data:`DEPENDENT`): ``r_I <= R_I - delta`` and ``tip_radius <= l_D / 2``.
When such a field is searched it is suggested *after* the fields it depends
on, as the fraction ``<name>_frac`` in [0, 1] of ``[low, min(high, bound)]``
(linear, or geometric for a log scale), so every suggested design meets the
bound and Optuna sees a fixed space (the Table I study has always sampled
``r_I`` this way). A trial whose dependent range is empty (``low`` above the
bound) and any design that breaks another rule of
:class:`~tendon_model.design.GripperDesign` (``R_M > delta``, the joint ranges,
...) is not simulated: it is PRUNED with ``pruned_reason = "constraint"`` and
the violated bound in ``constraint``.

Units: SI inside (:class:`SpaceParam` bounds and values), mm convention in
files and in :meth:`SearchSpace.to_dict`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from tendon_model.design import (
    DESIGN_SPACE,
    MM_FIELDS,
    N_PER_MM_FIELDS,
    OPTIMIZED,
    DesignSpace,
    GripperDesign,
)
from tendon_model.errors import ArgumentError, DesignError, InputFileError, UnknownKeyError

__all__ = [
    "SpaceParam",
    "SearchSpace",
    "SCALES",
    "DEPENDENT",
    "DEFAULT_SPACE_FILE",
    "EXTENDED_SPACE_FILE",
    "default_space",
    "load_space",
    "resolve_space",
    "resolve_base_design",
    "field_unit",
]

#: Scales of a searched field.
SCALES: tuple[str, ...] = ("linear", "log")
#: Fields whose upper bound depends on others: field -> (fields it depends on, bound text).
DEPENDENT: dict[str, tuple[tuple[str, ...], str]] = {
    "r_I": (("R_I", "delta"), "r_I <= R_I - delta"),
    "tip_radius": (("l_D",), "tip_radius <= l_D / 2"),
}
_HERE = Path(__file__).resolve().parent / "spaces"
#: The default space file: Table I's eight parameters.
DEFAULT_SPACE_FILE: Path = _HERE / "table1.toml"
#: The extended space: Table I plus the slider stroke and the tip radius (docs/study.md).
EXTENDED_SPACE_FILE: Path = _HERE / "extended.toml"

_BOOL_FIELDS = ("literal_mp_spring", "literal_stopper")
_FIELDS = tuple(f.name for f in fields(GripperDesign))
_NUMERIC = tuple(n for n in _FIELDS if n not in _BOOL_FIELDS)
_FORCE_FIELDS = frozenset({"T_pt", "T_max", "F_sl"})
_UNIT_SI = {
    "k_e": "N m/rad",
    "K_stop": "N m/rad",
    "K_damp": "N m s/rad",
    "tau_f": "N m",
    "mu_t": "1",
    "theta_e_ofs": "rad",
    "theta_ofs": "rad",
    "theta_M_max": "rad",
    "theta_I_max": "rad",
}


def field_unit(name: str, mm: bool = True) -> str:
    """Unit of a design field: in the mm convention (``mm=True``: mm, N/mm, N, ...) or SI."""
    if name in MM_FIELDS:
        return "mm" if mm else "m"
    if name in N_PER_MM_FIELDS:
        return "N/mm" if mm else "N/m"
    if name in _FORCE_FIELDS:
        return "N"
    return _UNIT_SI.get(name, "1")


def _to_mm(name: str, v: float) -> float:
    return v * 1e3 if name in MM_FIELDS else (v * 1e-3 if name in N_PER_MM_FIELDS else v)


def _from_mm(name: str, v: float) -> float:
    return v * 1e-3 if name in MM_FIELDS else (v * 1e3 if name in N_PER_MM_FIELDS else v)


@dataclass(frozen=True)
class SpaceParam:
    """One field of a search space, SI.

    Attributes
    ----------
    name : str
        A numeric :class:`~tendon_model.design.GripperDesign` field.
    low, high : float or None
        Bounds of a searched field (SI: m, N/m, N, rad, ...), ``low < high``; None when fixed.
    scale : {"linear", "log"}
        How the field is sampled between its bounds (``log`` needs ``low > 0``).
    value : float or None
        The value of a fixed field (SI); None when searched.
    """

    name: str
    low: float | None = None
    high: float | None = None
    scale: str = "linear"
    value: float | None = None

    @property
    def fixed(self) -> bool:
        """True for a fixed field."""
        return self.value is not None

    @property
    def dependent(self) -> bool:
        """True for a searched field with a moving upper bound (:data:`DEPENDENT`)."""
        return not self.fixed and self.name in DEPENDENT

    @property
    def optuna_name(self) -> str:
        """The Optuna parameter name: the field, or ``<field>_frac`` for a dependent field."""
        return f"{self.name}_frac" if self.dependent else self.name

    def to_dict(self) -> dict[str, Any]:
        """The entry of a space file (mm convention)."""
        if self.fixed:
            return {"value": _to_mm(self.name, self.value)}
        return {"low": _to_mm(self.name, self.low), "high": _to_mm(self.name, self.high), "scale": self.scale}


def _check_param(name: str, entry: Any, units: str, where: str) -> SpaceParam:
    """A :class:`SpaceParam` from one file entry, every value checked (errors name field and bound)."""
    if name not in _FIELDS:
        raise UnknownKeyError("design field of the search space", name, _NUMERIC)
    if name in _BOOL_FIELDS:
        raise ArgumentError(name, entry, "is a model flag, not a number: set it in the base design")
    conv = (lambda v: _from_mm(name, v)) if units == "mm" else (lambda v: v)

    def num(key: str, v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            raise ArgumentError(f"{name}.{key}", v, f"must be a finite number ({where})")
        return float(conv(float(v)))

    if not isinstance(entry, Mapping):  # a bare number in [search] or [fixed] is a fixed value
        return SpaceParam(name, value=num("value", entry))
    extra = [k for k in entry if k not in ("low", "high", "scale", "value")]
    if extra:
        raise UnknownKeyError(
            f"key of search-space field {name!r}", extra[0], ["low", "high", "scale", "value"]
        )
    if "value" in entry:
        if any(k in entry for k in ("low", "high", "scale")):
            raise ArgumentError(name, dict(entry), "give either value (fixed) or low/high/scale (searched)")
        return SpaceParam(name, value=num("value", entry["value"]))
    for k in ("low", "high"):
        if k not in entry:
            raise ArgumentError(f"{name}.{k}", None, f"is required for a searched field ({where})")
    lo, hi = num("low", entry["low"]), num("high", entry["high"])
    scale = entry.get("scale", "linear")
    if scale not in SCALES:
        raise UnknownKeyError(f"scale of search-space field {name!r}", scale, SCALES)
    if not lo < hi:
        raise ArgumentError(f"{name}.low", entry["low"], f"must be < {name}.high = {entry['high']} ({where})")
    if scale == "log" and lo <= 0:
        raise ArgumentError(f"{name}.low", entry["low"], f"must be > 0 for scale 'log' ({where})")
    return SpaceParam(name, lo, hi, scale)


@dataclass(frozen=True)
class SearchSpace:
    """The fields a study searches (bounds, scale) or fixes, SI; the rest come from the base design.

    Build it with :func:`load_space`, :meth:`from_dict`, :meth:`from_design_space` or
    :func:`default_space`; ``params`` is in :class:`~tendon_model.design.GripperDesign` field order.
    """

    params: tuple[SpaceParam, ...]
    #: Where the space came from (a file name or "Table I"), for messages only.
    source: str = "Table I"

    def __post_init__(self) -> None:
        names = [p.name for p in self.params]
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise ArgumentError(dup, "twice", "each field may appear once in a search space")
        if not any(not p.fixed for p in self.params):
            raise ArgumentError("search", "empty", "a search space must search at least one field")

    # -- construction ---------------------------------------------------------
    @classmethod
    def from_dict(cls, d: Mapping[str, Any], source: str = "search space") -> SearchSpace:
        """From the table of a space file: ``units`` ("mm" or "SI"), ``search`` and ``fixed`` tables.

        Raises
        ------
        ArgumentError, UnknownKeyError
            One line naming the field and the bound (unknown field, ``low >= high``, ``log``
            with ``low <= 0``, an unknown scale, a value that is not a finite number).
        """
        if not isinstance(d, Mapping):
            raise ArgumentError("search space", type(d).__name__, "must be a table")
        extra = [k for k in d if k not in ("units", "search", "fixed", "description")]
        if extra:
            raise UnknownKeyError("top-level key of a search space", extra[0], ["units", "search", "fixed"])
        units = d.get("units", "mm")
        if units not in ("mm", "SI"):
            raise UnknownKeyError("units", units, ["mm", "SI"])
        search, fixed = d.get("search", {}), d.get("fixed", {})
        for key, t in (("search", search), ("fixed", fixed)):
            if not isinstance(t, Mapping):
                raise ArgumentError(key, type(t).__name__, "must be a table of fields")
        both = [k for k in search if k in fixed]
        if both:
            raise ArgumentError(both[0], "searched and fixed", "each field may appear once in a search space")
        ps = {k: _check_param(k, v, units, source) for k, v in search.items()}
        for k, v in fixed.items():
            if isinstance(v, Mapping) and "value" not in v:
                raise ArgumentError(k, dict(v), "a [fixed] entry needs a value")
            p = _check_param(k, v, units, source)
            ps[k] = p
        order = [n for n in _FIELDS if n in ps]
        return cls(tuple(ps[n] for n in order), source)

    @classmethod
    def from_design_space(cls, space: DesignSpace = DESIGN_SPACE) -> SearchSpace:
        """The eight parameters of a :class:`~tendon_model.design.DesignSpace` box, linear (SI)."""
        lo = dict(zip(space.names, space.lower.tolist(), strict=True))
        hi = dict(zip(space.names, space.upper.tolist(), strict=True))
        src = "Table I" if space == DESIGN_SPACE else "design space"
        return cls(tuple(SpaceParam(n, lo[n], hi[n]) for n in OPTIMIZED), src)

    def to_dict(self) -> dict[str, Any]:
        """The space as a space file's table (mm convention), JSON-safe; what a study records."""
        return {
            "units": "mm",
            "search": {p.name: p.to_dict() for p in self.params if not p.fixed},
            "fixed": {p.name: p.to_dict()["value"] for p in self.params if p.fixed},
        }

    def to_toml(self) -> str:
        """The space as TOML text (mm convention)."""
        import tomli_w

        return tomli_w.dumps(self.to_dict())

    # -- views ------------------------------------------------------------------
    @property
    def searched(self) -> tuple[str, ...]:
        """Names of the searched fields, in field order."""
        return tuple(p.name for p in self.params if not p.fixed)

    @property
    def fixed_values(self) -> dict[str, float]:
        """The fixed fields, SI."""
        return {p.name: float(p.value) for p in self.params if p.fixed}

    def param(self, name: str) -> SpaceParam:
        """The entry of one field."""
        for p in self.params:
            if p.name == name:
                return p
        raise UnknownKeyError("field of this search space", name, [p.name for p in self.params])

    def suggest_order(self) -> list[SpaceParam]:
        """Searched fields in the order they are suggested: field order, each dependent
        field moved right after the last searched field it depends on (for Table I:
        ``l_D, l_P, l_M, R_I, r_I_frac, R_M, k_s, T_pt``, the order studies have always used)."""
        indep = [p for p in self.params if not p.fixed and not p.dependent]
        out = list(indep)
        for p in (p for p in self.params if p.dependent):
            parents = [i for i, q in enumerate(out) if q.name in DEPENDENT[p.name][0]]
            out.insert((max(parents) + 1) if parents else 0, p)
        return out

    def optuna_names(self) -> tuple[str, ...]:
        """The Optuna parameter names in suggestion order."""
        return tuple(p.optuna_name for p in self.suggest_order())

    def param_units(self) -> dict[str, str]:
        """Unit (SI) of each Optuna parameter (a dependent field's fraction is dimensionless)."""
        out = {}
        for p in self.suggest_order():
            if p.dependent:
                lo = f"{_to_mm(p.name, p.low):g} {field_unit(p.name)}"
                out[p.optuna_name] = f"1 (fraction of [{lo}, {DEPENDENT[p.name][1].split('<= ')[1]}])"
            else:
                out[p.optuna_name] = field_unit(p.name, mm=False)
        return out

    # -- designs ----------------------------------------------------------------
    def _dependent_range(self, p: SpaceParam, v: Mapping[str, float]) -> tuple[float, float]:
        bound = v["R_I"] - v["delta"] if p.name == "r_I" else v["l_D"] / 2
        return p.low, min(p.high, bound)

    def design(self, params: Mapping[str, float], base: GripperDesign) -> GripperDesign:
        """The design of a set of Optuna parameters (:meth:`optuna_names`, SI) on a base design.

        Raises
        ------
        DesignError
            A dependent field's range is empty (its ``low`` above the derived bound), or the
            design breaks a rule of :class:`~tendon_model.design.GripperDesign`; the error names
            the field and the bound.
        """
        v = {**base.to_dict(), **self.fixed_values}
        for p in self.suggest_order():
            if p.optuna_name not in params:
                raise DesignError(p.optuna_name, None, "is required (a study parameter)", missing=True)
            x = float(params[p.optuna_name])
            if not p.dependent:
                v[p.name] = x
                continue
            if not 0.0 <= x <= 1.0:
                raise DesignError(p.optuna_name, x, f"0 <= {p.optuna_name} <= 1")
            lo, hi = self._dependent_range(p, v)
            if hi < lo:
                bound = DEPENDENT[p.name][1]
                raise DesignError(
                    p.name,
                    lo,
                    f"{bound} = {_to_mm(p.name, hi):.6g} {field_unit(p.name)}: the searched range "
                    f"[{_to_mm(p.name, p.low):.6g}, {_to_mm(p.name, p.high):.6g}] {field_unit(p.name)} lies "
                    "above it",
                )
            if p.scale == "log":
                val = lo * (hi / lo) ** x
            else:
                val = lo + x * (hi - lo)
            v[p.name] = min(val, hi)
        return GripperDesign.from_dict(v)

    def suggest(self, trial: Any, base: GripperDesign) -> GripperDesign:
        """Ask an Optuna trial for one design (define-by-run) on ``base`` (see :meth:`design`)."""
        params = {}
        for p in self.suggest_order():
            if p.dependent:
                params[p.optuna_name] = trial.suggest_float(p.optuna_name, 0.0, 1.0)
            else:
                params[p.optuna_name] = trial.suggest_float(
                    p.optuna_name, p.low, p.high, log=p.scale == "log"
                )
        return self.design(params, base)

    def params_of(self, design: GripperDesign) -> dict[str, float]:
        """The Optuna parameters of a design (inverse of :meth:`design`), to enqueue it.

        Raises
        ------
        DesignError
            The design lies outside the space (a searched field outside its bounds, a fixed
            field with another value): one line naming the field and the bound.
        """
        v = design.to_dict()
        out: dict[str, float] = {}
        for p in self.params:
            x = float(v[p.name])
            unit = field_unit(p.name)
            if p.fixed:
                if not math.isclose(x, p.value, rel_tol=1e-9, abs_tol=1e-15):
                    raise DesignError(
                        p.name,
                        x,
                        f"{p.name} = {_to_mm(p.name, p.value):.6g} {unit} (fixed by the search space)",
                        shown=f"{_to_mm(p.name, x):.6g} {unit}",
                    )
                continue
            lo, hi = (p.low, p.high) if not p.dependent else self._dependent_range(p, v)
            if x < lo * (1 - 1e-12) - 1e-15 or x > hi * (1 + 1e-12) + 1e-15:
                raise DesignError(
                    p.name,
                    x,
                    f"{_to_mm(p.name, lo):.6g} <= {p.name} <= {_to_mm(p.name, hi):.6g} {unit} "
                    f"(the study's search space{', with ' + DEPENDENT[p.name][1] if p.dependent else ''})",
                    shown=f"{_to_mm(p.name, x):.6g} {unit}",
                )
            if p.dependent:
                if hi <= lo:
                    frac = 1.0
                elif p.scale == "log":
                    frac = math.log(x / lo) / math.log(hi / lo)
                else:
                    frac = (x - lo) / (hi - lo)
                out[p.optuna_name] = float(min(max(frac, 0.0), 1.0))
            else:
                out[p.optuna_name] = x
        return {n: out[n] for n in self.optuna_names()}

    def design_mm(self, design: GripperDesign) -> dict[str, float]:
        """What a trial records as ``design_mm``: the 8 Table I parameters and every searched field (mm)."""
        mm = design.to_mm()
        names = [*OPTIMIZED, *(n for n in self.searched if n not in OPTIMIZED)]
        return {k: float(mm[k]) for k in names}

    def check(self, base: GripperDesign) -> None:
        """Refuse a space whose bounds break a design rule on their own, naming the field and bound.

        Each searched bound and each fixed value is put into the base design alone; an error
        about that same field (e.g. ``x_max > 0``) is re-raised naming the space's bound. Rules
        that tie fields together are left to the trials (pruned as ``constraint``).
        """
        for p in self.params:
            for label, x in (("value", p.value),) if p.fixed else (("low", p.low), ("high", p.high)):
                change = {p.name: x}
                if p.name == "r_I":  # the moving bound is checked per trial, not here
                    change["R_I"] = max(base.R_I, x + base.delta)
                elif p.name == "tip_radius":
                    change["l_D"] = max(base.l_D, 2 * x)
                try:
                    base.replace(**change)
                except DesignError as e:
                    if e.field == p.name:
                        raise DesignError(
                            f"{p.name}.{label}" if not p.fixed else p.name,
                            x,
                            f"{e.bound} (search space {self.source})",
                            shown=f"{_to_mm(p.name, x):.6g} {field_unit(p.name)}",
                        ) from None

    def difference(self, other: Mapping[str, Any]) -> list[str]:
        """How a recorded space (:meth:`to_dict` form) differs from this one, as readable items."""
        mine = self.to_dict()
        out = []
        for kind in ("search", "fixed"):
            a, b = other.get(kind, {}) or {}, mine[kind]
            for k in [*a, *(k for k in b if k not in a)]:
                if k not in b:
                    out.append(f"{k} {kind} in the study, not in this run")
                elif k not in a:
                    out.append(f"{k} {kind} in this run, not in the study")
                elif a[k] != b[k]:
                    u = field_unit(k)
                    out.append(f"{k} {_show(a[k])} {u} in the study, {_show(b[k])} {u} in this run")
        return out


def _show(entry: Any) -> str:
    if isinstance(entry, Mapping):
        s = f"[{entry.get('low'):g}, {entry.get('high'):g}]"
        return s + (f" {entry.get('scale')}" if entry.get("scale", "linear") != "linear" else "")
    return f"{entry:g}" if isinstance(entry, (int, float)) else repr(entry)


def default_space() -> SearchSpace:
    """The paper's Table I space (the eight parameters, linear, :data:`DESIGN_SPACE`'s bounds)."""
    return SearchSpace.from_design_space(DESIGN_SPACE)


def load_space(path: str | Path) -> SearchSpace:
    """Read a space file (``.toml`` or ``.json``, mm convention unless ``units = "SI"``).

    Raises
    ------
    FileNotFoundError, InputFileError
        No such file, or not a readable TOML/JSON table.
    ArgumentError, UnknownKeyError
        A field or bound that is not valid, naming the field and the bound.
    """
    from tendon_model.io import parse_data_file, read_input_file

    p = Path(path)
    data = parse_data_file(
        read_input_file(p, "search-space file", (".toml", ".json")), p, "search-space file"
    )
    if not isinstance(data, dict):
        raise InputFileError("search-space file", p, "must hold a table (units, search, fixed)")
    return SearchSpace.from_dict(data, source=p.name)


def resolve_space(space: Any) -> SearchSpace:
    """A :class:`SearchSpace` from ``None`` (Table I), a path, a mapping, a DesignSpace or a SearchSpace."""
    if space is None:
        return default_space()
    if isinstance(space, SearchSpace):
        return space
    if isinstance(space, DesignSpace):
        return SearchSpace.from_design_space(space)
    if isinstance(space, (str, Path)):
        return load_space(space)
    if isinstance(space, Mapping):
        return SearchSpace.from_dict(space)
    raise ArgumentError("space", type(space).__name__, "must be a SearchSpace, a space file or a table")


def resolve_base_design(base: Any, constants: Mapping[str, Any] | None = None) -> GripperDesign:
    """The base design: ``None``/``"paper"`` (Table I optimum), a design file or a GripperDesign,
    with ``constants`` (SI) laid over it."""
    from tendon_model.design import named_design

    if base is None:
        d = GripperDesign.paper_optimum()
    elif isinstance(base, GripperDesign):
        d = base
    elif isinstance(base, (str, Path)):
        d = named_design(base)
    else:
        raise ArgumentError(
            "base_design", type(base).__name__, "must be 'paper', a design file or a GripperDesign"
        )
    return d.replace(**dict(constants)) if constants else d
