"""The physics engine beneath a grasp trial: one trial definition, several contact models.

A trial (:mod:`planar_sim.trial`) is defined once: the phases, the tension ramp
and the palm feedback, the joint torques of eq. 1 and eq. 7-10 from
:mod:`tendon_model`, the belt against the slider law, the disturbance drawn
from the seed, the checks, the fall and outcome rules and the result. What
moves the bodies and resolves their contacts is an :class:`Engine`, chosen
with ``engine=`` on :func:`~planar_sim.trial.run_trial` and everything above
it:

``"pymunk"`` (default)
    Chipmunk through Pymunk: the hand's links as separate bodies held by pivot
    and rotary-limit joints, solved by sequential impulses
    (:mod:`planar_sim.world`, :mod:`planar_sim.hand`). Its solver settings are
    the protocol's (``dt``, ``substeps``, ``iterations``, the two corrections).
``"mujoco"``
    MuJoCo: the hand as a kinematic tree in reduced coordinates (hinges with
    limits, the parallel-link stopper as a fixed-tendon limit), soft contacts
    solved by MuJoCo's convex optimisation (:mod:`planar_sim.mujoco_world`).
    Its solver settings are :class:`MujocoSettings`.

The contract between the trial and an engine is the planar state of seven
bodies (``palm``, ``pp1``, ``dp1``, ``pp2``, ``dp2``, ``belt``, ``object``)
in Pymunk's units (mm, g, s; angles rad, counter-clockwise), read from
:attr:`Engine.state` after every :meth:`Engine.step`, and the loads on them
(force g mm/s^2 at the centre of mass, torque g mm^2/s^2) written to
:attr:`Engine.load` before it. Each engine maps them to its own coordinates.
The few questions a trial asks beyond that (which hand parts touch the object,
how low its lowest point is, whether a joint came apart) are methods.

A new engine is a subclass of :class:`Engine` and of :class:`EngineSettings`,
registered in :data:`ENGINES` and built by :func:`planar_sim.engines.build_engine`.
This module is the contract and the settings only: it imports no engine, and the
engines (:mod:`planar_sim.world`, :mod:`planar_sim.mujoco_world`) import it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import Any, ClassVar

from tendon_model.errors import ArgumentError, CrawlergripError, UnknownKeyError

__all__ = [
    "BODY_NAMES",
    "ENGINES",
    "Engine",
    "EngineSettings",
    "MujocoSettings",
    "PymunkSettings",
    "engine_settings",
    "engine_list",
    "engine_names",
]

#: The bodies of the state/load contract, in this order.
BODY_NAMES: tuple[str, ...] = ("palm", "pp1", "dp1", "pp2", "dp2", "belt", "object")

#: Hand parts as they are named in contact reports (:attr:`TrialResult.contacts`).
PART_NAMES: tuple[str, ...] = ("palm", "PP1", "DP1", "PP2", "DP2", "belt")


class Engine:
    """One trial's physical world in some engine, behind the trial loop's contract.

    Attributes
    ----------
    name : str
        The engine's name (a key of :data:`ENGINES`).
    state : sequence of float
        After :meth:`step`: per body its angle (rad), position of its frame origin (mm; a link's
        origin is its proximal joint), velocity of its centre of mass (mm/s) and angular velocity
        (rad/s), at the indices :meth:`state_index` gives.
    load : mutable sequence of float
        Per body the force at its centre of mass (g mm/s^2) and the torque (g mm^2/s^2) that the
        next :meth:`step` applies, at the indices :meth:`load_index` gives.
    positions_first : bool
        True when a step moves the bodies with their velocities before it applies the loads
        (Chipmunk's order), False for semi-implicit Euler (velocities first, MuJoCo's): the
        belt's implicit update predicts the slider end one position update further ahead
        in the first case.
    y_palm0 : float
        Palm (MP joint) height at the start, m.
    tip_target : float
        Lowest fingertip height the palm feedback allows, m.
    tip_centre : float
        Distance of a DP's tip-arc centre from its IP, mm.
    belt_offset : float
        Distance of the belt body's origin from the IP along finger 2's DP, mm.
    object_moment : float
        The object's moment of inertia about its centre of mass, g mm^2 (0 for a static object).
    """

    name: ClassVar[str] = ""
    state: Sequence[float]
    load: Any
    positions_first: bool = True
    y_palm0: float = 0.0
    tip_target: float = 0.0
    tip_centre: float = 0.0
    belt_offset: float = 0.0
    object_moment: float = 0.0

    def state_index(self, body: str, field: str) -> int:
        """Index into :attr:`state` of ``body``'s ``field`` (angle, x, y, vx, vy, w)."""
        raise NotImplementedError

    def load_index(self, body: str, field: str) -> int:
        """Index into :attr:`load` of ``body``'s ``field`` (fx, fy, torque)."""
        raise NotImplementedError

    def step(self) -> None:
        """Apply :attr:`load`, advance one trial-loop step (``protocol.dt``), refresh :attr:`state`."""
        raise NotImplementedError

    def place_belt(self, x: float, y: float) -> None:
        """Put the belt body's origin back at ``(x, y)`` (mm), its nominal place on the DP."""
        raise NotImplementedError

    def set_palm_velocity(self, vy: float) -> None:
        """Drive the palm upwards at ``vy`` (mm/s) from now on."""
        raise NotImplementedError

    def tangential_tip(self, cx: float, cy: float, cd: float, sd: float, v: float) -> None:
        """Run the belt round its tip arc (the ``belt_tip_tangential`` option).

        ``(cx, cy)`` is the tip-arc centre (mm), ``(cd, sd)`` the DP's direction, ``v`` the belt
        speed (mm/s, towards the palm positive). Engines that cannot move a surface refuse the
        option when they are built.
        """
        raise NotImplementedError

    def touches_hand(self) -> bool:
        """True when any hand part is in contact with the object now."""
        raise NotImplementedError

    def contacts(self) -> tuple[list[str], dict[str, float]]:
        """Hand parts touching the object now (sorted :data:`PART_NAMES`) and their normal forces, N."""
        raise NotImplementedError

    def object_bottom(self) -> float:
        """Height of the object's lowest point, mm."""
        raise NotImplementedError

    def joint_gap(self, max_gap: float) -> tuple[float, str]:
        """Largest separation of a pivot (mm) and, when it exceeds ``max_gap`` (mm), a reason naming it."""
        raise NotImplementedError

    def ground_penetration(self) -> float:
        """How deep the object is below the ground's surface, mm (0 when above it or without ground)."""
        raise NotImplementedError

    def health(self) -> str:
        """Why the engine's own state is unphysical ("" if it is not): a solver's reset or failure."""
        return ""

    def loop_ops(self) -> dict[str, Callable[..., Any]]:
        """The operations the trial's step calls (:data:`planar_sim.step.ENGINE_OPS`), by name.

        Each takes a first argument it ignores (the compiled loop passes its engine's pointers
        there, :mod:`planar_sim.jit`) and then the arguments of :meth:`step`,
        :meth:`place_belt`, :meth:`set_palm_velocity`, :meth:`touches_hand` and
        :meth:`tangential_tip`, whatever they are when this is called (a test may wrap them).
        """
        step, place, palm, touches, tip = (
            self.step,
            self.place_belt,
            self.set_palm_velocity,
            self.touches_hand,
            self.tangential_tip,
        )
        return {
            "engine_step": lambda _h: step(),
            "place_belt": lambda _h, x, y: place(x, y),
            "set_palm_velocity": lambda _h, vy: palm(vy),
            "touches_hand": lambda _h: touches(),
            "tangential_tip": lambda _h, cx, cy, cd, sd, v: tip(cx, cy, cd, sd, v),
        }


class EngineSettings:
    """An engine's own solver settings: frozen, validated, serialisable, with a tighter reference."""

    name: ClassVar[str] = ""

    def reference(self) -> EngineSettings:
        """The tighter settings a default-settings result is checked against."""
        raise NotImplementedError

    def check_available(self) -> EngineSettings:
        """Itself, or a :class:`~tendon_model.errors.CrawlergripError` saying how to install the
        engine's package (checked once, before any trial or worker process starts)."""
        return self

    def to_dict(self) -> dict[str, Any]:
        """The settings' fields (SI), with ``"engine"`` naming the engine."""
        out: dict[str, Any] = {"engine": self.name}
        for f in fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> EngineSettings:
        """Inverse of :meth:`to_dict` (``"engine"`` may be present); unknown keys raise."""
        d = dict(d)
        d.pop("engine", None)
        names = [f.name for f in fields(cls)]  # type: ignore[arg-type]
        for k in d:
            if k not in names:
                raise UnknownKeyError(f"{cls.name} setting", k, names)
        kw = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
        return cls(**kw)

    def replace(self, **changes: Any) -> EngineSettings:
        """A copy with some settings changed, validated again; unknown names raise."""
        names = [f.name for f in fields(self)]  # type: ignore[arg-type]
        for k in changes:
            if k not in names:
                raise UnknownKeyError(f"{self.name} setting", k, names)
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]


@dataclass(frozen=True)
class PymunkSettings(EngineSettings):
    """Pymunk (Chipmunk) as the engine. Its solver settings are the protocol's own.

    The time step, substeps, iterations and the joint and contact corrections are
    fields of :class:`~planar_sim.protocol.TrialProtocol` (they were the only engine's
    settings before there were two); :meth:`TrialProtocol.reference` tightens them.
    """

    name: ClassVar[str] = "pymunk"

    def reference(self) -> PymunkSettings:
        """Itself: Pymunk's reference is :meth:`TrialProtocol.reference`."""
        return self


def _check(name: str, ok: bool, bound: str, value: Any) -> None:
    if not ok:
        raise ArgumentError(f"mujoco setting {name}", value, bound)


@dataclass(frozen=True)
class MujocoSettings(EngineSettings):
    """MuJoCo as the engine, with its own solver settings (chosen by its own convergence check).

    The trial loop still runs every ``protocol.dt``; MuJoCo makes ``substeps`` steps of
    ``protocol.dt / substeps`` in each. Contacts and limits are MuJoCo's soft constraints:
    a constraint's ``solref = (timeconst, dampratio)`` says how fast a violation is removed,
    ``solimp`` how much of the constraint force acts at a given depth. The defaults, and
    the convergence table that chose them, are in docs/simulation.md ("Two engines").

    Attributes
    ----------
    substeps : int
        MuJoCo steps per trial-loop step.
    iterations : int
        Main solver iterations (Newton) per step.
    ls_iterations : int
        Line-search iterations per solver iteration.
    tolerance : float
        Solver tolerance (MuJoCo's ``opt.tolerance``), dimensionless.
    contact_timeconst : float
        ``solref`` time constant of the contacts, s (MuJoCo enforces at least twice its step).
    contact_dampratio : float
        ``solref`` damping ratio of the contacts.
    limit_timeconst : float
        ``solref`` time constant of the joint ranges, the MP stop and the parallel-link stopper, s.
    solimp : tuple of float
        ``(d0, dwidth, width)`` of MuJoCo's impedance (``width`` in m), for contacts and limits.
    cone : str
        ``"elliptic"`` or ``"pyramidal"`` friction cone.
    impratio : float
        Ratio of frictional to normal impedance (elliptic cones), dimensionless, >= 1.
    noslip_iterations : int
        Iterations of MuJoCo's no-slip post-solve (0: off). On by default: without it MuJoCo's
        soft friction lets a held object creep (a pinch holding 0.8 of its Coulomb limit crept
        2.7 mm/s, and one at 0.9 of it fell), which Coulomb friction does not allow;
        docs/simulation.md ("Two engines: MuJoCo's settings").
    palm_mass : float
        Mass of the palm body, kg: the palm is driven at the commanded speed, so it only needs to
        be heavy enough that the hand's reactions within one step do not move it (its velocity and
        height are set before every step).
    """

    name: ClassVar[str] = "mujoco"
    substeps: int = 1
    iterations: int = 50
    ls_iterations: int = 20
    tolerance: float = 1e-10
    contact_timeconst: float = 0.002
    contact_dampratio: float = 1.0
    limit_timeconst: float = 0.001
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.0005)
    cone: str = "elliptic"
    impratio: float = 1.0
    noslip_iterations: int = 10
    palm_mass: float = 100.0

    def __post_init__(self) -> None:
        for name in ("substeps", "iterations", "ls_iterations", "noslip_iterations"):
            v = getattr(self, name)
            ok = isinstance(v, int) and not isinstance(v, bool)
            low = 0 if name == "noslip_iterations" else 1
            _check(name, ok and low <= v <= 1000, f"an integer in [{low}, 1000]", v)
        for name in ("tolerance", "contact_timeconst", "contact_dampratio", "limit_timeconst", "palm_mass"):
            v = getattr(self, name)
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v < 1e6
            _check(name, ok, "a number in (0, 1e6)", v)
        s = self.solimp
        ok = isinstance(s, tuple) and len(s) == 3 and all(isinstance(v, (int, float)) for v in s)
        _check("solimp", ok, "three numbers (d0, dwidth, width)", s)
        _check("solimp", 0 < s[0] <= s[1] < 1 and s[2] > 0, "0 < d0 <= dwidth < 1 and width > 0", s)
        _check("cone", self.cone in ("elliptic", "pyramidal"), "'elliptic' or 'pyramidal'", self.cone)
        ok = isinstance(self.impratio, (int, float)) and self.impratio >= 1
        _check("impratio", ok, ">= 1", self.impratio)

    def reference(self) -> MujocoSettings:
        """A quarter of the step, five times the iterations (main and no-slip), the same time constants.

        Like Pymunk's reference (:meth:`TrialProtocol.reference`), the rates at which the soft
        constraints remove a violation are kept, not stiffened: a different time constant is a
        different contact model, not a finer solution of the same one.
        """
        return dataclasses.replace(
            self,
            substeps=4 * self.substeps,
            iterations=min(5 * self.iterations, 1000),
            ls_iterations=min(2 * self.ls_iterations, 1000),
            noslip_iterations=min(5 * self.noslip_iterations, 1000),
        )

    def check_available(self) -> MujocoSettings:
        """Itself, or a :class:`~tendon_model.errors.CrawlergripError` saying how to install MuJoCo."""
        try:
            import mujoco  # noqa: F401
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise CrawlergripError(f"{MUJOCO_MISSING} (import failed: {e})") from None
        return self


#: What a missing ``mujoco`` package is told with (the mujoco extra).
MUJOCO_MISSING = "engine 'mujoco' needs the mujoco package: pip install 'crawlergrip[mujoco]'"


#: The engines by name.
ENGINES: dict[str, type[EngineSettings]] = {"pymunk": PymunkSettings, "mujoco": MujocoSettings}


def engine_names() -> tuple[str, ...]:
    """The names :func:`engine_settings` accepts."""
    return tuple(ENGINES)


def engine_settings(engine: str | EngineSettings | dict | None = None) -> EngineSettings:
    """The settings of an engine given by name, settings object or settings dict (default Pymunk).

    Parameters
    ----------
    engine : str, EngineSettings, dict or None
        ``"pymunk"``, ``"mujoco"`` (their default settings), a settings object (returned as it
        is), a dict from :meth:`EngineSettings.to_dict`, or None for ``"pymunk"``.

    Returns
    -------
    EngineSettings

    Raises
    ------
    UnknownKeyError
        An unknown engine name (the message lists the valid ones).
    """
    if engine is None:
        return PymunkSettings()
    if isinstance(engine, EngineSettings):
        return engine
    if isinstance(engine, dict):
        name = engine.get("engine", "pymunk")
        cls = ENGINES.get(name) if isinstance(name, str) else None
        if cls is None:
            raise UnknownKeyError("engine", name, engine_names())
        return cls.from_dict(engine)
    if isinstance(engine, str):
        key = engine.strip().lower()
        if key not in ENGINES:
            raise UnknownKeyError("engine", engine, engine_names())
        return ENGINES[key]()
    raise UnknownKeyError("engine", engine, engine_names())


def engine_list(engines: str | Sequence[Any] | None) -> list[EngineSettings]:
    """Engines from ``"pymunk,mujoco"`` or a sequence of names or settings, each at most once.

    Raises
    ------
    UnknownKeyError
        An unknown engine name.
    ArgumentError
        An engine named twice.
    """
    if isinstance(engines, str):
        engines = [e for e in engines.split(",") if e.strip()]
    got = [engine_settings(e) for e in engines or ()]
    names = [g.name for g in got]
    if len(set(names)) != len(names):
        raise ArgumentError("engines", ",".join(names), "each engine at most once")
    return got
