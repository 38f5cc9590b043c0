"""The record that makes a study's scores comparable: simulation protocol and randomization.

A study's configuration records the simulation protocol (``protocol``: every
field of :class:`planar_sim.protocol.TrialProtocol`, :func:`protocol_config`)
and the domain randomization of the robust objective (``randomization``, null
without one). A run that joins the study with either different is refused
with a :class:`~analysis.study.StudyError` naming what differs
(:func:`check_protocol`, :func:`check_randomization`). Each scored trial
records ``protocol`` = ``{"dt": s, "hash": ...}`` (:func:`protocol_hash`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from typing import Any

from .._util import json_safe
from ._storage import StudyError

__all__ = ["protocol_config", "protocol_hash", "check_protocol", "check_randomization"]

#: Config key of the simulation protocol (absent in studies created before it was recorded).
_PROTOCOL_KEY = "protocol"
#: Config key of the domain randomization of the scores (absent: none, as before it existed).
_RANDOMIZATION_KEY = "randomization"


def protocol_config(kind: str, protocol: Any) -> dict[str, Any] | None:
    """The simulation protocol scores are made with, as a JSON-safe dict; None for the analytic objective.

    Parameters
    ----------
    kind : str
        :func:`objective_kind` of the objective.
    protocol : planar_sim.protocol.TrialProtocol or mapping, optional
        Default ``TrialProtocol()`` (None when the simulator is not installed).
    """
    if kind == "analytic":
        return None
    if protocol is None:
        try:
            from planar_sim.protocol import TrialProtocol
        except ImportError:  # no simulator here: nothing to record
            return None
        protocol = TrialProtocol()
    d = protocol.to_dict() if hasattr(protocol, "to_dict") else dict(protocol)
    return json_safe(d)


def protocol_hash(protocol: Mapping[str, Any]) -> str:
    """A short (12 hex digits) SHA-256 of a protocol's fields, to tell protocols apart in trial records.

    Parameters
    ----------
    protocol : mapping
        ``TrialProtocol.to_dict()`` (SI values).

    Returns
    -------
    str
    """
    text = json.dumps(json_safe(dict(protocol)), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _protocol_difference(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """``field old -> new`` for every field where two protocol dicts differ (missing: "absent")."""
    out = []
    for k in [*new, *(k for k in old if k not in new)]:
        a, b = old.get(k, "absent"), new.get(k, "absent")
        if a != b:
            out.append(f"{k} {a!r} -> {b!r}")
    return out


def check_protocol(study_name: str, old_config: Mapping[str, Any], protocol: dict[str, Any] | None) -> None:
    """Refuse (:class:`StudyError`) to join a study scored with another protocol (no record: compatible)."""
    if _PROTOCOL_KEY not in old_config:
        return  # created before protocols were recorded: unknown, treated as compatible
    old = old_config[_PROTOCOL_KEY]
    if old == protocol:
        return
    if old is None or protocol is None:

        def word(d: Any) -> str:
            return "none (no simulator)" if d is None else "recorded"

        diff = [f"protocol {word(old)} -> {word(protocol)}"]
    else:
        diff = _protocol_difference(old, protocol)
    shown = ", ".join(diff[:4]) + (f" (+{len(diff) - 4} more)" if len(diff) > 4 else "")
    raise StudyError(
        f"study {study_name!r} was scored with another simulation protocol: {shown}; scores "
        "would not be comparable (start a new study)"
    )


def check_randomization(study_name: str, old_config: Mapping[str, Any], new: dict[str, Any] | None) -> None:
    """Refuse (:class:`StudyError`) to join a study scored with another randomization (absent: none)."""
    old = old_config.get(_RANDOMIZATION_KEY)
    if old == new:
        return

    def word(d: Any) -> str:
        if d is None:
            return "none"
        from ..scoring import ROBUST_RANDOMIZATION

        return "robust" if d == json_safe(ROBUST_RANDOMIZATION.to_dict()) else json.dumps(d)

    hint = "; resume it with --robust (randomize=True)" if word(old) == "robust" and new is None else ""
    hint = "; resume it with --no-robust (randomize=False)" if old is None else hint
    raise StudyError(
        f"study {study_name!r} was scored with randomization {word(old)}; this run asks "
        f"{word(new)} (scores would not be comparable{hint})"
    )
