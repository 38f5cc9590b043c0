"""The result of one grasp trial: score, outcome, what happened when, optional traces.

A :class:`TrialResult` is plain data (SI units) that serialises to JSON and
knows how to draw itself (:meth:`TrialResult.filmstrip`,
:meth:`TrialResult.animate`, both in :mod:`planar_sim.render`, the only module
that imports matplotlib).
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from tendon_model.io import atomic_write_text

__all__ = ["TrialResult", "OUTCOMES", "STOP_REASONS", "TRACE_FIELDS", "stop_reason"]

#: How a trial can end. ``power``: held, touching a PP or the palm at lift start;
#: ``pinch``: held by the DPs only; ``ejected``: the closing pushed the object out
#: of the hand; ``dropped``: touched by the fingers but not lifted; ``invalid``:
#: the simulation became unphysical (never scored).
OUTCOMES: tuple[str, ...] = ("power", "pinch", "ejected", "dropped", "invalid")

#: Why a trial stopped (:attr:`TrialResult.ended_by`), in plain words: the one place where a
#: stored stop reason is turned into text a user reads (CLI, report, notebooks). How the grasp
#: ended is :attr:`TrialResult.outcome`, a separate question: a ``pinch`` trial can stop because
#: the object later fell out of the hand.
STOP_REASONS: dict[str, str] = {
    "cap": "held up to the lift limit",
    "fell": "the object fell out of the hand during the lift",
    "ground": "the object touched the ground again during the lift",
    "not_grasped": "nothing held the object when the lift was to start",
    "no_lift": "closing only (the protocol has no lift)",
    "invalid": "the simulation became unphysical",
}


def stop_reason(ended_by: str) -> str:
    """Plain words for a stored stop reason (:attr:`TrialResult.ended_by`).

    Parameters
    ----------
    ended_by : str
        ``"cap"``, ``"fell"``, ``"ground"``, ``"not_grasped"``, ``"no_lift"`` or ``"invalid"``.

    Returns
    -------
    str
        The reason as a phrase, e.g. ``"the object fell out of the hand during the lift"``;
        an unknown or empty value is returned quoted (``"stop reason 'x'"``) or as ``"unknown"``.
    """
    if not ended_by:
        return "unknown"
    return STOP_REASONS.get(ended_by, f"stop reason {ended_by!r}")


#: Columns of the traces, in order (SI: s, rad, m, N).
TRACE_FIELDS: tuple[str, ...] = (
    "t",
    "theta_M1",
    "theta_I1",
    "theta_M2",
    "theta_I2",
    "theta_c",
    "x_s",
    "T_m",
    "T_s",
    "y_palm",
    "obj_x",
    "obj_y",
    "obj_angle",
    "mode",
)


@dataclass
class TrialResult:
    """What one trial produced.

    Attributes
    ----------
    lift_height : float
        Score: the largest height the object itself was lifted while held, m (0 for
        ``ejected``/``dropped``/``invalid``; capped at the protocol's lift cap).
    outcome : str
        One of :data:`OUTCOMES`.
    invalid_reason : str
        Why the trial is invalid ("" otherwise).
    ended_by : str
        ``"cap"``, ``"fell"`` (moved ``fall_margin`` relative to the palm),
        ``"ground"`` (touched the ground again), ``"no_lift"`` (protocol without
        lift), ``"not_grasped"`` or ``"invalid"``.
    mode_times : dict
        First time (s) each slider mode ``"b"`` and ``"c"`` was reached (absent if never).
    joint_extremes : dict
        ``{"theta_M1": (min, max), "theta_I1": ..., "theta_M2": ..., "theta_I2": ...}``: the
        extreme angles of each joint over the trial, rad, read every step. A maximum at
        ``design.theta_M_max`` (or ``theta_I_max``) means the design lives on its range stop.
    max_joint_gap_held : float
        Largest stretch of a pivot joint (MP or IP) seen while the object was held in the lift,
        m (read every ``check_every`` steps).
    max_penetration_held : float
        Deepest the object sank into the ground while it was held in the lift, m (0 when it never
        touched the ground then).
    mode_switches : list of (float, str, str)
        Every change of the slider mode (time s, from, to), at most 64 kept.
    slider_travel : float
        Largest slider position reached, m.
    crawler_travel : float
        Belt displacement over the trial, ``theta_c`` at the end, m.
    contacts : list of str
        Hand parts touching the object at the end of closing (lift start):
        ``palm``, ``PP1``, ``DP1``, ``PP2``, ``DP2``, ``belt``.
    contact_forces : dict
        Normal force of each touching part at the end of closing, N.
    closing_time : float
        Time at which the lift started (end of ramp and hold), s.
    steps : int
        Time steps simulated.
    seed : int
    dt : float
        s.
    iterations : int
    versions : dict
        Package versions.
    wall_time : float
        Wall-clock time of the trial, s (the only field that varies between identical runs).
    design : dict
        The design's fields (SI).
    object : dict
        The object's fields (SI).
    protocol : dict
        The protocol's fields (SI).
    traces : dict of numpy.ndarray or None
        Time series (columns :data:`TRACE_FIELDS`) sampled every ``trace_every`` steps.
    engine : str
        The physics engine that simulated the trial (``"pymunk"`` or ``"mujoco"``,
        :mod:`planar_sim.engine`).
    engine_settings : dict
        The engine's own solver settings (:meth:`EngineSettings.to_dict`); empty for Pymunk,
        whose settings are the protocol's.
    """

    lift_height: float
    outcome: str
    invalid_reason: str = ""
    ended_by: str = ""
    mode_times: dict = field(default_factory=dict)
    joint_extremes: dict = field(default_factory=dict)
    max_joint_gap_held: float = 0.0
    max_penetration_held: float = 0.0
    mode_switches: list = field(default_factory=list)
    slider_travel: float = 0.0
    crawler_travel: float = 0.0
    contacts: list = field(default_factory=list)
    contact_forces: dict = field(default_factory=dict)
    closing_time: float = 0.0
    steps: int = 0
    seed: int = 0
    dt: float = 0.0
    iterations: int = 0
    versions: dict = field(default_factory=dict)
    wall_time: float = 0.0
    design: dict = field(default_factory=dict)
    object: dict = field(default_factory=dict)
    protocol: dict = field(default_factory=dict)
    traces: dict | None = None
    engine: str = "pymunk"
    engine_settings: dict = field(default_factory=dict)

    @property
    def valid(self) -> bool:
        """False for an invalid trial."""
        return self.outcome != "invalid"

    @property
    def power_grasp(self) -> bool:
        """True when the trial ended in a power grasp."""
        return self.outcome == "power"

    def to_dict(self, traces: bool = True) -> dict[str, Any]:
        """A JSON-ready dict; traces as lists (or None with ``traces=False``)."""
        d = {f.name: copy.deepcopy(getattr(self, f.name)) for f in fields(self) if f.name != "traces"}
        d["mode_switches"] = [list(m) for m in self.mode_switches]
        d["joint_extremes"] = {k: list(v) for k, v in self.joint_extremes.items()}
        d["traces"] = None
        if traces and self.traces is not None:
            d["traces"] = {k: np.asarray(v).tolist() for k, v in self.traces.items()}
        return d

    def to_json(self, path: str | Path | None = None, traces: bool = False, indent: int | None = 2) -> str:
        """JSON text of :meth:`to_dict`; also written to ``path`` when given (atomically)."""
        text = json.dumps(self.to_dict(traces=traces), indent=indent, sort_keys=True)
        if path is not None:
            atomic_write_text(path, text + "\n")
        return text

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrialResult:
        """Inverse of :meth:`to_dict`."""
        d = dict(d)
        if d.get("traces") is not None:
            tr = {}
            for k, v in d["traces"].items():
                tr[k] = np.asarray(v, dtype=str if k == "mode" else float)
            d["traces"] = tr
        d["mode_switches"] = [tuple(m) for m in d.get("mode_switches", [])]
        d["joint_extremes"] = {k: tuple(v) for k, v in d.get("joint_extremes", {}).items()}
        return cls(**d)

    def fingerprint(self) -> dict[str, Any]:
        """Everything except the wall time: equal for identical inputs, bit for bit."""
        d = self.to_dict(traces=True)
        d.pop("wall_time")
        return d

    def describe_end(self) -> str:
        """How the trial ended, in words: the outcome, the lift height (mm) and why it stopped.

        Returns
        -------
        str
            E.g. ``"pinch, lift 315 mm; stopped: the object fell out of the hand during the lift"``.
        """
        return f"{self.outcome}, lift {self.lift_height * 1e3:.0f} mm; stopped: {stop_reason(self.ended_by)}"

    def summary(self) -> str:
        """One readable line: outcome, lift height (mm), stop reason, slider and belt travel (mm)."""
        s = (
            f"{self.object.get('spec', '?')}: {self.describe_end()}; "
            f"slider travel {self.slider_travel * 1e3:.1f} mm, belt moved "
            f"{self.crawler_travel * 1e3:.1f} mm over the trial; contacts {','.join(self.contacts) or '-'}"
        )
        if self.invalid_reason:
            s += f"; invalid: {self.invalid_reason}"
        return s

    def filmstrip(self, path: str | Path, n_frames: int = 6, **kw: Any) -> Path:
        """Draw a row of frames of the trial to ``path`` (PNG, PDF, SVG); needs traces."""
        from .render import filmstrip

        return filmstrip(self, path, n_frames=n_frames, **kw)

    def animate(self, path: str | Path, fps: int = 25, **kw: Any) -> Path:
        """Write an animation (GIF; MP4 when the suffix is .mp4 and ffmpeg exists); needs traces."""
        from .render import animate

        return animate(self, path, fps=fps, **kw)
