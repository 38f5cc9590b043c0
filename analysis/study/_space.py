"""The define-by-run search space of a study: parameters, designs, warm-start designs.

Optuna parameters are SI: ``l_D``, ``l_P``, ``l_M``, ``R_I``, ``R_M`` in m,
``k_s`` in N/m, ``T_pt`` in N, all uniform inside the Table I box. ``r_I``
depends on ``R_I`` (``4 mm <= r_I <= R_I - delta``); it is sampled after
``R_I`` as the dimensionless fraction ``r_I_frac`` of that range, so every
suggested design is feasible and the search space is the same for every
trial (CMA-ES and fANOVA need a fixed space; a range that moved with ``R_I``
would drop ``r_I`` from both). The design actually scored, with ``r_I``, is
stored in every trial's user attributes (``design_mm``, mm convention).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from tendon_model.design import (
    DESIGN_SPACE,
    MM_FIELDS,
    N_PER_MM_FIELDS,
    OPTIMIZED,
    DesignSpace,
    GripperDesign,
    load_design,
)
from tendon_model.errors import ArgumentError, DesignError

__all__ = [
    "STUDY_PARAMS",
    "PARAM_UNITS",
    "suggest_design",
    "design_from_params",
    "design_params",
    "design_mm",
    "constants_mm",
    "widest_hand",
    "load_warm_start",
    "enqueue",
]

#: Optuna parameter names in the order they are suggested (``r_I_frac`` after ``R_I``).
STUDY_PARAMS: tuple[str, ...] = ("l_D", "l_P", "l_M", "R_I", "r_I_frac", "R_M", "k_s", "T_pt")

#: Unit of each Optuna parameter.
PARAM_UNITS: dict[str, str] = {
    "l_D": "m",
    "l_P": "m",
    "l_M": "m",
    "R_I": "m",
    "r_I_frac": "1 (fraction of [4 mm, R_I - delta])",
    "R_M": "m",
    "k_s": "N/m",
    "T_pt": "N",
}


def suggest_design(
    trial: Any, space: DesignSpace = DESIGN_SPACE, constants: Mapping[str, Any] | None = None
) -> GripperDesign:
    """Ask an Optuna trial for one design (define-by-run); always feasible.

    Parameters
    ----------
    trial : optuna.trial.Trial
        The trial to ask.
    space : DesignSpace
        Bounds (SI); default the paper's Table I.
    constants : mapping, optional
        Non-optimized design fields, SI (e.g. ``{"x_max": 0.015}``).

    Returns
    -------
    GripperDesign
        SI design; ``r_I = r_I_lo + r_I_frac * (R_I - delta - r_I_lo)``, m.
    """
    lo = dict(zip(space.names, space.lower.tolist(), strict=True))
    hi = dict(zip(space.names, space.upper.tolist(), strict=True))
    v: dict[str, float] = {}
    for name in STUDY_PARAMS:
        if name == "r_I_frac":
            v[name] = trial.suggest_float(name, 0.0, 1.0)
        else:
            v[name] = trial.suggest_float(name, lo[name], hi[name])
    return design_from_params(v, space, constants)


def design_from_params(
    params: Mapping[str, float], space: DesignSpace = DESIGN_SPACE, constants: Mapping[str, Any] | None = None
) -> GripperDesign:
    """The design of a set of study parameters (:data:`STUDY_PARAMS`, SI).

    Parameters
    ----------
    params : mapping
        Values of :data:`STUDY_PARAMS` (lengths m, ``k_s`` N/m, ``T_pt`` N,
        ``r_I_frac`` dimensionless in [0, 1]).
    space : DesignSpace
        Bounds of ``r_I`` (its lower bound and ``delta``).
    constants : mapping, optional
        Non-optimized fields, SI.

    Returns
    -------
    GripperDesign
        SI design.
    """
    missing = [k for k in STUDY_PARAMS if k not in params]
    if missing:
        raise DesignError(missing[0], None, "is required (a study parameter)")
    r_lo = float(space.lower[space.names.index("r_I")])
    r_hi = float(space.r_I_upper(float(params["R_I"])))
    frac = float(params["r_I_frac"])
    if not 0.0 <= frac <= 1.0:
        raise DesignError("r_I_frac", frac, "0 <= r_I_frac <= 1")
    r_I = min(r_lo + frac * (r_hi - r_lo), r_hi)
    d = {k: float(params[k]) for k in OPTIMIZED if k != "r_I"}
    d["r_I"] = r_I
    return GripperDesign.from_dict({**dict(constants or {}), **d})


def design_params(design: GripperDesign, space: DesignSpace = DESIGN_SPACE) -> dict[str, float]:
    """The study parameters of a design (inverse of :func:`design_from_params`).

    Parameters
    ----------
    design : GripperDesign
        SI design inside the search box.
    space : DesignSpace
        The search box.

    Returns
    -------
    dict
        :data:`STUDY_PARAMS` in order (SI; ``r_I_frac`` dimensionless).

    Raises
    ------
    DesignError
        Naming the bound when the design lies outside the search box (a study cannot enqueue it).
    """
    bad = space.violations(design)
    if bad:
        raise DesignError("design", bad[0], "must lie inside the study's search box (Table I)")
    r_lo = float(space.lower[space.names.index("r_I")])
    r_hi = float(space.r_I_upper(design.R_I))
    frac = 1.0 if r_hi <= r_lo else (design.r_I - r_lo) / (r_hi - r_lo)
    out = {k: float(getattr(design, k)) for k in STUDY_PARAMS if k != "r_I_frac"}
    out["r_I_frac"] = float(min(max(frac, 0.0), 1.0))
    return {k: out[k] for k in STUDY_PARAMS}


def design_mm(design: GripperDesign) -> dict[str, float]:
    """The 8 optimized parameters of a design in the mm convention (lengths mm, ``k_s`` N/mm, ``T_pt`` N)."""
    mm = design.to_mm()
    return {k: float(mm[k]) for k in OPTIMIZED}


def constants_mm(constants: Mapping[str, Any]) -> dict[str, Any]:
    """Non-optimized design fields (SI) in the mm convention: lengths mm, ``K`` N/mm, others unchanged."""
    return {
        k: v * 1e3 if k in MM_FIELDS else (v * 1e-3 if k in N_PER_MM_FIELDS else v)
        for k, v in constants.items()
    }


def widest_hand(
    space: DesignSpace = DESIGN_SPACE, constants: Mapping[str, Any] | None = None
) -> GripperDesign:
    """The design of the search box whose open hand is widest (largest ``l_M`` and ``l_P``), SI.

    The open aperture ``l_M + 2 l_P cos(theta_ofs - pi/2) - t`` grows with
    both lengths, so an object wider than this hand fits no design of the box.

    Parameters
    ----------
    space : DesignSpace
        The search box.
    constants : mapping, optional
        Non-optimized fields, SI.

    Returns
    -------
    GripperDesign
    """
    hi = dict(zip(space.names, space.upper.tolist(), strict=True))
    return GripperDesign.paper_optimum(**dict(constants or {})).replace(l_P=hi["l_P"], l_M=hi["l_M"])


def load_warm_start(source: Any, k: int = 10) -> list[GripperDesign]:
    """Designs to enqueue from a screening result, a list of designs or a file.

    Parameters
    ----------
    source : ScreeningResult, sequence of GripperDesign, str or Path
        A result with ``.top(k)``; designs; or a file: a screening table
        written by ``ScreeningResult.save`` (``.csv``/``.parquet``), a design file
        (``.toml``/``.json``, see :func:`tendon_model.design.load_design`), a
        JSON list of designs (mm convention) or a JSON object with a list
        ``designs`` (or ``top``).
    k : int
        How many designs to take from a screening result (its best ``k``).

    Returns
    -------
    list of GripperDesign
        SI designs.
    """
    if source is None:
        return []
    if hasattr(source, "top"):
        return list(source.top(k))
    if isinstance(source, (str, Path)):
        return _warm_start_file(Path(source), k)
    out = list(source)
    for d in out:
        if not isinstance(d, GripperDesign):
            raise ArgumentError("warm_start", type(d).__name__, "must hold GripperDesign objects")
    return out


def _warm_start_file(p: Path, k: int) -> list[GripperDesign]:
    if not p.exists():
        raise FileNotFoundError(f"warm-start file not found: {p}")
    if not p.is_file():
        raise ArgumentError("warm-start", str(p), "must be a regular file (not a folder, FIFO or device)")
    if p.suffix in (".csv", ".parquet"):
        from ..screening import ScreeningResult

        return list(ScreeningResult.load(p).top(k))
    if p.suffix == ".json":
        from tendon_model.design import design_from_table
        from tendon_model.errors import InputFileError
        from tendon_model.io import parse_data_file, read_input_file

        data = parse_data_file(read_input_file(p, "warm-start file", (".json",)), p, "warm-start file")
        if not isinstance(data, (list, dict)):
            raise InputFileError("warm-start file", p, "must hold a list of designs or a design")
        items = data if isinstance(data, list) else data.get("designs", data.get("top"))
        if isinstance(items, list):
            out = []
            for d in items[:k] if k else items:
                d = d.get("design", d) if isinstance(d, dict) else d
                if not isinstance(d, dict):
                    raise InputFileError("warm-start file", p, "each entry must be a table of fields")
                out.append(design_from_table({x: y for x, y in d.items() if x != "units"}, "mm"))
            return out
    return [load_design(p)]


def enqueue(study: Any, designs: Sequence[GripperDesign], origin: str, space: DesignSpace) -> int:
    """Enqueue designs (skipping any already enqueued) with the user attribute ``origin``; returns how many.

    Parameters
    ----------
    study : optuna.Study
        The study.
    designs : sequence of GripperDesign
        SI designs inside the search box.
    origin : str
        ``"paper"`` or ``"warm_start"``.
    space : DesignSpace
        The search box.
    """
    for d in designs:
        study.enqueue_trial(design_params(d, space), user_attrs={"origin": origin}, skip_if_exists=True)
    return len(designs)
