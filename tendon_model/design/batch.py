"""N designs at once: :class:`DesignBatch`, a struct of arrays with GripperDesign's field names."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import fields
from typing import Any

import numpy as np

from ..errors import ArgumentError, DesignError
from .fields import _BOOL_FIELDS, OPTIMIZED
from .gripper import _NUMERIC, GripperDesign
from .rules import _check_keys, _validate

__all__ = ["DesignBatch"]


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
        _check_keys(arrays, [f.name for f in fields(GripperDesign)])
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
        _validate(data, index=np.arange(n), numeric=_NUMERIC)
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
