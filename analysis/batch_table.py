"""Resumable result tables of batch evaluations (:func:`analysis.batch.evaluate_batch` writes them).

A table is a CSV file with one row per finished evaluation: its key (:func:`row_key`, a hash of
the input row and of the evaluation's configuration), its row number, the inputs (SI, with units
in the column names) and the outputs. Rows are appended with one ``write`` each and flushed, and
a reader ignores a trailing line without its newline, so a crash never leaves a half row that is
read back. A sidecar ``<table>.settings.json`` (:func:`batch_settings`) records the settings a
table was written with; a rerun with other settings is refused with a :class:`BatchError` naming
what differs.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from tendon_model.design import OPTIMIZED
from tendon_model.errors import ArgumentError, CrawlergripError

__all__ = ["BatchError", "row_key", "read_batch_table", "batch_settings", "settings_path"]

_KEY_COL = "key"
_ROW_COL = "row"


class BatchError(CrawlergripError):
    """A row of a batch evaluation failed; the message names the row and the cause."""


# keys and the results table


def _config_text(fn: Callable, config: Any) -> str:
    if config is None:
        config = getattr(fn, "config", None)
        if callable(config):
            config = config()
    if config is None:
        config = {"fn": f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', type(fn).__name__)}"}
    return json.dumps(config, sort_keys=True, default=str)


def row_key(x: np.ndarray, config_text: str) -> str:
    """Key of one evaluation: SHA-256 (hex, 24 chars) of the row's float64 bytes and the config.

    Parameters
    ----------
    x : numpy.ndarray, shape (D,)
        The input row (SI units for design vectors).
    config_text : str
        Canonical JSON text of the evaluation configuration.
    """
    h = hashlib.sha256(np.ascontiguousarray(x, dtype="<f8").tobytes())
    h.update(config_text.encode())
    return h.hexdigest()[:24]


#: SI unit suffix of each design field in a results-table header (``l_D_m``, ``k_s_N_per_m``, ``T_pt_N``).
_SI_SUFFIX = {**{n: "m" for n in OPTIMIZED if n not in ("k_s", "T_pt")}, "k_s": "N_per_m", "T_pt": "N"}


def _names(fn: Callable, attr: str, n: int, prefix: str) -> list[str]:
    names = getattr(fn, attr, None)
    if names is not None and len(names) == n:
        names = list(names)
    elif prefix == "x" and n == len(OPTIMIZED):
        names = list(OPTIMIZED)
    else:
        return [f"{prefix}{i}" for i in range(n)]
    if prefix == "x":
        return [f"{c}_{_SI_SUFFIX[c]}" if c in _SI_SUFFIX else c for c in names]
    units = getattr(fn, "output_units", None)
    if units is not None and len(units) == n:
        return [c if u in ("", "1") else f"{c}_{u}" for c, u in zip(names, units, strict=True)]
    return names


def read_batch_table(path: str | Path):
    """Read a results table written by :func:`evaluate_batch` into a pandas DataFrame.

    A trailing line without its newline (a write cut by a crash) is ignored.
    """
    import pandas as pd

    header, rows = _read_rows(Path(path))
    return pd.DataFrame([[float(v) if i > 0 else v for i, v in enumerate(r)] for r in rows], columns=header)


def _read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    text = path.read_text()
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    lines = list(csv.reader(io.StringIO(text)))
    if not lines:
        return [], []
    header, body = lines[0], lines[1:]
    return header, [r for r in body if len(r) == len(header)]


class _Table:
    """Append-only CSV of finished rows; one ``os.write`` + fsync per row."""

    def __init__(self, path: Path, header: list[str]):
        self.path = path
        self.header = header
        new = not path.exists() or path.stat().st_size == 0
        if not new:
            self._trim_partial_line()
        self.fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        if new:
            self._write(header)

    def _trim_partial_line(self) -> None:
        with open(self.path, "rb+") as f:
            data = f.read()
            if data and not data.endswith(b"\n"):
                f.truncate(data.rfind(b"\n") + 1)

    def _write(self, fields: list[Any]) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(fields)
        try:
            os.write(self.fd, buf.getvalue().encode())
            os.fsync(self.fd)
        except OSError as e:  # "No space left on device", "File too large": name the table
            raise OSError(e.errno, e.strerror or str(e), str(self.path)) from None

    def append(self, key: str, row: int, x: np.ndarray, y: np.ndarray) -> None:
        self._write([key, row, *(repr(float(v)) for v in x), *(repr(float(v)) for v in y)])

    def close(self) -> None:
        os.close(self.fd)


#: Entries of an evaluation config that are the settings of a table (``protocol`` recorded as a digest).
SETTING_KEYS: tuple[str, ...] = (
    "objects",
    "trials",
    "seed",
    "protocol",
    "randomize",
    "invalid",
    "constants",
    "metrics",
    "fn",
)


def settings_path(table: str | Path) -> Path:
    """The sidecar of a results table: ``<table>.settings.json``."""
    table = Path(table)
    return table.with_name(table.name + ".settings.json")


def _digest(v: Any) -> str | None:
    if v is None:
        return None
    text = json.dumps(v, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def batch_settings(config_text: str) -> dict[str, Any]:
    """The settings a results table is written with, from the evaluation's canonical config text.

    Parameters
    ----------
    config_text : str
        JSON text of the evaluation configuration (as it enters the row keys).

    Returns
    -------
    dict
        The entries of :data:`SETTING_KEYS` present in the config, with
        ``protocol`` replaced by ``protocol_digest`` (12 hex digits of the
        SHA-256 of its JSON); empty when the config is not a table.
    """
    try:
        cfg = json.loads(config_text)
    except ValueError:
        return {}
    if not isinstance(cfg, dict):
        return {}
    out: dict[str, Any] = {}
    for k in SETTING_KEYS:
        if k in cfg:
            if k == "protocol":
                out["protocol_digest"] = _digest(cfg[k])
            else:
                out[k] = cfg[k]
    return out


def _check_settings(path: Path, settings: dict[str, Any], existing: bool) -> None:
    """Refuse to resume ``path`` with other settings; record them for a new table."""
    from tendon_model.io import atomic_write_text

    side = settings_path(path)
    if existing:
        if not side.exists():
            return  # written before sidecars: resumed as before
        try:
            old = json.loads(side.read_text()).get("settings", {})
        except (OSError, ValueError, AttributeError):
            raise BatchError(
                f"out {path}: its settings file {side} is unreadable; move one of them away"
            ) from None
        diff = [
            k for k in dict.fromkeys([*old, *settings]) if old.get(k, "absent") != settings.get(k, "absent")
        ]
        if diff:
            shown = "; ".join(
                f"{k} {old.get(k, 'absent')!r} -> {settings.get(k, 'absent')!r}" for k in diff[:3]
            )
            raise BatchError(
                f"out {path} was written with other settings ({shown}); resuming would mix two result "
                "sets: use another file, or move this one away"
            )
        return
    atomic_write_text(
        side, json.dumps({"table": path.name, "settings": settings}, indent=2, default=str) + "\n"
    )


def _load_done(path: Path, d: int) -> tuple[list[str] | None, dict[str, np.ndarray]]:
    if not path.exists() or path.stat().st_size == 0:
        return None, {}
    header, rows = _read_rows(path)
    if len(header) < 2 + d + 1 or header[0] != _KEY_COL or header[1] != _ROW_COL:
        raise ArgumentError(
            "out",
            str(path),
            f"must be a results table written by evaluate_batch (columns key, row, {d} inputs, outputs)",
        )
    done = {r[0]: np.array([float(v) for v in r[2 + d :]]) for r in rows}
    return header, done
