"""Screening tables on disk: a CSV or parquet table in the mm convention and its ``.meta.json`` beside it.

:func:`write_table` and :func:`read_table` are what :meth:`ScreeningResult.save`
and :meth:`ScreeningResult.load` call; :func:`table_unit` says how each column
is written.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tendon_model.design import MM_FIELDS, N_PER_MM_FIELDS, OPTIMIZED
from tendon_model.errors import CrawlergripError, UnknownKeyError
from tendon_model.io import temp_beside

from .._util import json_safe

__all__ = ["meta_path", "read_table", "table_unit", "write_table"]

_SUFFIXES = [".csv", ".parquet"]


def meta_path(table: str | Path) -> Path:
    """``<table>.meta.json``: the metadata file beside a screening table."""
    return Path(str(table) + ".meta.json")


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def table_unit(name: str) -> tuple[str, float] | None:
    """How a screening column is written to a file: its unit suffix and the factor from SI.

    Design lengths in mm (``l_D_mm``), ``k_s`` in N/mm (``k_s_N_per_mm``), forces and
    tensions in N (``T_pt_N``, ``grasp_force_min_N``), metric lengths in mm; the mm
    convention of design files and of the console. Dimensionless and boolean columns
    (and metrics of unknown unit) keep their bare name.

    Parameters
    ----------
    name : str
        A design field or a metric of :data:`tendon_model.statics.METRICS`.

    Returns
    -------
    (str, float) or None
        ``(suffix, factor)``: the file holds ``value_SI * factor`` in column ``name + "_" + suffix``.
    """
    if name in MM_FIELDS:
        return "mm", 1e3
    if name in N_PER_MM_FIELDS:
        return "N_per_mm", 1e-3
    if name == "T_pt":
        return "N", 1.0
    from tendon_model.statics import METRICS

    unit = METRICS.get(name, ("",))[0]
    return {"m": ("mm", 1e3), "N": ("N", 1.0), "rad": ("rad", 1.0)}.get(unit)


def _to_file_units(df: Any) -> tuple[Any, dict[str, str]]:
    """The table with unit-suffixed columns in file units, and column -> unit."""
    out, units = {}, {}
    for c in df.columns:
        u = table_unit(c)
        if u is None:
            out[c] = df[c]
        else:
            out[f"{c}_{u[0]}"] = df[c] * u[1]
            units[f"{c}_{u[0]}"] = u[0].replace("_per_", "/")
    return type(df)(out), units


def _from_file_units(df: Any, names: Sequence[str]) -> Any:
    """Undo :func:`_to_file_units` for the given SI names; tables with bare SI names pass unchanged."""
    rename, scale = {}, {}
    for n in names:
        u = table_unit(n)
        if u is not None and f"{n}_{u[0]}" in df.columns and n not in df.columns:
            rename[f"{n}_{u[0]}"] = n
            scale[n] = u[1]
    df = df.rename(columns=rename)
    for n, f in scale.items():
        df[n] = df[n].astype(float) / f
    return df


def _check_suffix(path: Path) -> None:
    if path.suffix not in _SUFFIXES:
        raise UnknownKeyError("screening file suffix", path.suffix, _SUFFIXES)


def write_table(result: Any, path: str | Path) -> Path:
    """Write a screening result's table (``.csv`` or ``.parquet``) and ``<path>.meta.json`` beside it.

    The file is in the mm convention with the unit in every dimensional column's name
    (``l_D_mm``, ``k_s_N_per_mm``, ``T_pt_N``, ``aperture_rest_mm``; see :func:`table_unit`);
    the metadata lists them (``column_units``).

    Both files are written in full to temporary files first (nothing is
    left behind when that fails, and an existing pair stays as it was),
    then renamed, the metadata first. The metadata records the table's
    SHA-256 (``table_sha256``), so :func:`read_table` recognizes a table and a
    metadata file that do not belong together (a save interrupted between
    the two renames).

    Parameters
    ----------
    result : ScreeningResult
        What to write (its ``to_dataframe()``, SI, and ``metadata()``).
    path : str or Path
        The table.

    Returns
    -------
    Path
        The path of the table.
    """
    path = Path(path)
    _check_suffix(path)
    mpath = meta_path(path)
    df, units = _to_file_units(result.to_dataframe())
    tmp_table = tmp_meta = None
    try:
        tmp_table = temp_beside(path)
        if path.suffix == ".parquet":
            df.to_parquet(tmp_table, index=False)
        else:
            df.to_csv(tmp_table, index=False)
        meta = {
            **result.metadata(),
            "table_file": path.name,
            "table_sha256": _sha256(tmp_table),
            "column_units": units,
        }
        tmp_meta = temp_beside(mpath)
        tmp_meta.write_text(json.dumps(json_safe(meta), indent=2) + "\n")
        for tmp in (tmp_meta, tmp_table):
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
            os.chmod(tmp, 0o644)
        os.replace(tmp_meta, mpath)
        tmp_meta = None
        os.replace(tmp_table, path)
        tmp_table = None
    finally:
        for tmp in (tmp_table, tmp_meta):
            if tmp is not None:
                tmp.unlink(missing_ok=True)
    return path


def _read_meta(path: Path) -> dict[str, Any]:
    mpath = meta_path(path)
    if not mpath.is_file():
        raise CrawlergripError(
            f"screening table {path} has no metadata file {mpath.name} beside it "
            "(ScreeningResult.save writes both)"
        )
    try:
        meta = json.loads(mpath.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise CrawlergripError(f"screening metadata {mpath} is not valid JSON: {e}") from None
    if not isinstance(meta, dict):
        raise CrawlergripError(f"screening metadata {mpath} must hold a JSON object")
    missing_keys = [k for k in ("rules", "objective", "seed", "method") if k not in meta]
    if missing_keys:
        raise CrawlergripError(f"screening metadata {mpath} lacks the key(s) {', '.join(missing_keys)}")
    want = meta.get("table_sha256")
    if want is not None and want != _sha256(path):
        raise CrawlergripError(
            f"screening table {path} does not match its metadata {mpath.name} "
            "(a save was interrupted or one file was replaced); screen again"
        )
    return meta


def read_table(path: str | Path) -> dict[str, Any]:
    """Read a table written by :func:`write_table`, as the fields of a :class:`ScreeningResult`.

    Parameters
    ----------
    path : str or Path
        The table (``.csv`` or ``.parquet``); its ``.meta.json`` must lie beside it.

    Returns
    -------
    dict
        ``X``, ``metrics``, ``passed``, ``objective``, ``rules``, ``objective_spec``,
        ``seed``, ``method``, ``constants``, ``versions``, ``wall_time`` (SI).

    Raises
    ------
    CrawlergripError
        The table or its ``.meta.json`` is missing or unreadable, lacks a
        required column or key, or the two do not belong together (the
        table's SHA-256 differs from the one the metadata recorded; files
        saved before that was recorded are not checked).
    """
    import pandas as pd

    from tendon_model.statics import METRICS

    path = Path(path)
    _check_suffix(path)
    if not path.is_file():
        raise CrawlergripError(f"screening table {path} does not exist (or is not a file)")
    meta = _read_meta(path)
    try:
        df = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
    except (ValueError, OSError, ImportError) as e:
        raise CrawlergripError(f"cannot read screening table {path}: {type(e).__name__}: {e}") from None
    df = _from_file_units(df, (*OPTIMIZED, *METRICS))  # older tables: bare SI names, read as they are
    missing = [c for c in (*OPTIMIZED, "objective") if c not in df.columns]
    if missing:
        raise CrawlergripError(
            f"screening table {path} lacks the column(s) {', '.join(missing)} "
            "(not written by ScreeningResult.save?)"
        )
    rules = [c[3:] for c in df.columns if c.startswith("ok_")]
    skip = {*OPTIMIZED, "feasible", "failed", "objective", "rank", *(f"ok_{r}" for r in rules)}
    wall = meta.get("wall_time_s")
    return {
        "X": df[list(OPTIMIZED)].to_numpy(dtype=float),
        "metrics": {c: df[c].to_numpy(dtype=float) for c in df.columns if c not in skip},
        "passed": {r: df[f"ok_{r}"].to_numpy(dtype=bool) for r in rules},
        "objective": df["objective"].to_numpy(dtype=float),
        "rules": meta["rules"],
        "objective_spec": meta["objective"],
        "seed": meta["seed"],
        "method": meta["method"],
        "constants": meta.get("constants", {}),
        "versions": meta.get("versions", {}),
        "wall_time": math.nan if wall is None else wall,  # json_safe writes NaN as null
    }
