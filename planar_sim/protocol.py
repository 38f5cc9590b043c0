"""The trial protocol: every number that says how one grasp trial is run (SI units).

A :class:`TrialProtocol` is a frozen dataclass validated on construction. Its
defaults are those of ``docs/simulation.md`` ("Trial
protocol" and "Values the paper does not give"); the world constants that the
paper leaves open (finger mass, belt inertia and drag, contact frictions) live
here too, so that a trial is fully described by ``(design, object, protocol, seed)``.

A few fields exist only to let the simulator be checked against the
quasi-static model (``tests/integration/test_sim_vs_statics.py``):
``fixed_tension`` (hold one tension instead of the ramp), ``gravity``,
``lift``, ``static_object``, ``ground`` and ``crawler_blocked``.

Two opt-in fields test hypotheses about the paper's power grasps
(``docs/simulation.md``, "Untested hypotheses"): ``belt_tip_tangential`` and
``palm_feedback_until_contact``. Both default to False (the documented
behaviour).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from typing import Any

from tendon_model.errors import ProtocolError, UnknownKeyError

__all__ = ["TrialProtocol", "DISTURBANCE_KINDS"]

#: Disturbance laws: ``"proportional"`` (force ``c_F*h``, torque ``c_tau*h``) or
#: ``"inertial"`` (force ``m*c_a*h``, torque ``I*c_alpha*h``).
DISTURBANCE_KINDS: tuple[str, ...] = ("proportional", "inertial")

#: Opt-in switches (off by default).
_OPT_IN = ("belt_tip_tangential", "palm_feedback_until_contact")
_BOOLS = frozenset(
    {
        "gravity",
        "lift",
        "static_object",
        "ground",
        "crawler_blocked",
        "palm_feedback",
        "palm_feedforward",
        *_OPT_IN,
    }
)
_INTS = frozenset({"iterations", "substeps", "trace_every", "check_every"})


@dataclass(frozen=True)
class TrialProtocol:
    """How one grasp trial is simulated.

    Parameters
    ----------
    dt : float
        Time step of the trial loop, s: the tendon torques, the slider and belt, the palm
        feedback and the disturbance are updated once per ``dt`` (a 1 kHz controller).
    substeps : int
        Pymunk steps per ``dt`` (the solver's step is ``dt / substeps``, :attr:`physics_dt`);
        torques and forces are held over them.
    iterations : int
        Pymunk solver iterations per Pymunk step.
    joint_correction : float
        Fraction of a joint's position error (pivot stretch, stop overshoot) the solver removes
        per Pymunk step (Pymunk's ``error_bias`` is set to ``(1 - joint_correction)**(1/dt)``). Pymunk's
        default, 10% per 1/60 s frame, is only 0.63% per 1 ms step: under the tendon's N m torques
        the joints then drifted apart by millimetres.
    contact_correction : float
        The same for contact penetration (``space.collision_bias``), per Pymunk step. The default,
        0.00158 per 0.25 ms step, is Pymunk's own rate (10% per 1/60 s frame, 6.3 per second). A
        stiffer rate is a different contact model, not a better solution of this one: the belt's
        tip arc rides on the belt body, so a stiff push-out of the fingertips where they meet
        drives the belt along its groove (the free-crawler slider 7.4 mm off the statics at 5% per
        step, against 0.04 mm here) and the l_D = 40 mm variant lost the power grasp the statics
        predict (``tests/integration/test_sim_vs_statics.py``).
    tip_clearance : float
        Height of the lower fingertip above the ground at the start and during closing, m.
    palm_clearance : float
        Gap kept between the palm's underside and the top of a tall object at the start, m.
        The hand approaches from above and stops at whichever comes first: the
        tips at ``tip_clearance`` or the palm at ``palm_clearance`` above the object.
    ramp_time : float
        Duration of the linear tension ramp 0 -> ``design.T_max``, s.
    hold_max : float
        Longest hold at ``T_max`` before lifting, s.
    settle_speed : float
        The hold ends early once every joint speed stays below this, rad/s ...
    settle_time : float
        ... for this long, s.
    lift_speed : float
        Palm lift speed, m/s.
    lift_cap : float
        Lift height that ends a trial as a success, m.
    disturbance : str
        ``"proportional"`` or ``"inertial"`` (see :data:`DISTURBANCE_KINDS`).
    c_F : float
        Force gain of the proportional disturbance, N/m of lift.
    c_tau : float
        Torque gain of the proportional disturbance, N m/m of lift.
    c_a : float
        Acceleration gain of the inertial disturbance, (m/s^2)/m of lift.
    c_alpha : float
        Angular acceleration gain of the inertial disturbance, (rad/s^2)/m of lift.
    disturbance_period : float
        The disturbance direction and torque sign are redrawn this often, s.
    hold_margin : float
        The object counts as held while it stays within this distance of where
        it sat in the hand at lift start, m; the score is the largest lift of
        the object itself while held.
    fall_margin : float
        The object has fallen once it moved this far relative to the palm, m.
    min_hold_height : float
        A lift score below this means the object was not really lifted (``"dropped"``), m.
    finger_density : float
        Effective density of the 3D-printed links, kg/m^3.
    finger_depth : float
        Out-of-plane width of the links and palm, m.
    belt_mass : float
        Mass of the crawler belt body (a regularisation of the massless belt), kg.
    belt_drag : float
        Viscous drag of the belt, N s/m.
    friction_belt : float
        Belt-object friction coefficient.
    friction_finger : float
        Finger/palm-object friction coefficient.
    friction_ground : float
        Ground-object friction coefficient.
    palm_gain_time : float
        Time constant of the palm-height feedback during closing, s.
    max_palm_speed : float
        Speed limit of the palm feedback, m/s.
    trace_every : int
        Steps between trace samples when traces are recorded.
    check_every : int
        Steps between validity checks (the fall, the score and the ground contact in the lift are
        checked every step).
    max_speed : float
        A body faster than this makes the trial invalid, m/s.
    max_joint_gap : float
        A pivot joint stretched more than this makes the trial invalid, m.
    max_penetration : float
        The object sunk deeper than this into the ground makes the trial invalid, m.
    max_stop_violation : float
        A stopper or MP stop violated by more than this makes the trial invalid, rad.
    fixed_tension : float or None
        Validation hook: hold this motor tension (N) from t = 0 instead of the ramp.
    gravity : bool
        Validation hook: gravity on (True) or off.
    lift : bool
        Validation hook: lift after the hold (True) or end the trial there.
    static_object : bool
        Validation hook: the object is a fixed rigid block.
    ground : bool
        Validation hook: include the ground.
    crawler_blocked : bool
        Validation hook: lock the belt to its finger (theta_c fixed).
    palm_feedback : bool
        Validation hook: palm-height feedback during closing (False: the palm stays put).
    palm_feedforward : bool
        The palm feedback cancels the lower tip's speed relative to the palm (from the finger's
        joint rates) besides correcting the height error; False: pure proportional feedback, under
        which a fast-closing tip sags by speed x ``palm_gain_time`` and drags on the ground.
    placement_offset : float
        Horizontal offset of the object's start position from the palm centre, m (positive
        towards finger 1, the right); used by domain randomization of the placement.
    belt_tip_tangential : bool
        Opt-in (default False: on the tip circle the belt surface moves with the belt body, along
        the DP axis). True: every step the tip circle's friction surface gets a Pymunk
        ``surface_velocity`` (world axes) so that, at the point of the circle nearest the object,
        the belt surface moves tangentially to the arc at the belt speed ``v`` of the step start
        (from the outer side round the tip to the inner face): the offset is ``v*(1 - sin(phi))``
        along the arc's tangent, ``phi`` the angle of that point from the DP axis towards the inner
        face (clamped to +-90 deg), so nothing changes where the arc meets the inner face
        (``phi`` = 90 deg) and the whole belt speed is added at the very tip (``phi`` = 0). The
        offset is one step late (the belt speed of the step start) and acts on friction only; the
        friction on the arc still loads the belt equation through its component along the DP axis
        only (the rest goes through the groove into the DP), and the offset also applies to the
        arc's contacts with finger 1 and the ground.
    palm_feedback_until_contact : bool
        Opt-in (default False: the palm-height feedback runs through closing and hold). True: the
        feedback runs only until the first contact between the object and any hand part (palm,
        links or belt); from then on the palm holds its height until the lift starts.
    """

    dt: float = 5e-4
    substeps: int = 2
    iterations: int = 20
    joint_correction: float = 0.1
    contact_correction: float = 0.00158
    tip_clearance: float = 1e-3
    palm_clearance: float = 1e-3
    ramp_time: float = 1.0
    hold_max: float = 0.5
    settle_speed: float = 0.05
    settle_time: float = 0.05
    lift_speed: float = 0.5
    lift_cap: float = 3.0
    disturbance: str = "proportional"
    c_F: float = 40.0
    c_tau: float = 1.0
    c_a: float = 400.0
    c_alpha: float = 4000.0
    disturbance_period: float = 0.1
    hold_margin: float = 0.010
    fall_margin: float = 0.025
    min_hold_height: float = 0.005
    finger_density: float = 600.0
    finger_depth: float = 0.030
    belt_mass: float = 0.005
    belt_drag: float = 0.5
    friction_belt: float = 1.0
    friction_finger: float = 0.5
    friction_ground: float = 0.5
    palm_gain_time: float = 0.005
    max_palm_speed: float = 1.0
    trace_every: int = 20
    check_every: int = 20
    max_speed: float = 20.0
    max_joint_gap: float = 0.005
    max_penetration: float = 0.004
    max_stop_violation: float = 0.2
    fixed_tension: float | None = None
    gravity: bool = True
    lift: bool = True
    static_object: bool = False
    ground: bool = True
    crawler_blocked: bool = False
    palm_feedback: bool = True
    palm_feedforward: bool = True
    placement_offset: float = 0.0
    belt_tip_tangential: bool = False
    palm_feedback_until_contact: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in _BOOLS:
                if not isinstance(v, bool):
                    raise ProtocolError(f.name, v, "must be a bool")
            elif f.name in _INTS:
                if isinstance(v, bool) or not isinstance(v, int):
                    raise ProtocolError(f.name, v, "must be an int")
            elif f.name == "disturbance":
                if v not in DISTURBANCE_KINDS:
                    raise UnknownKeyError("disturbance kind", v, DISTURBANCE_KINDS)
            elif f.name == "fixed_tension":
                if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                    raise ProtocolError(f.name, v, "must be None or a finite tension >= 0 N")
            else:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise ProtocolError(f.name, v, "must be a finite real number")
                object.__setattr__(self, f.name, float(v))
        self._check_bounds()

    def _check_bounds(self) -> None:
        def need(name: str, ok: bool, bound: str) -> None:
            if not ok:
                raise ProtocolError(name, getattr(self, name), bound)

        need("dt", 1e-5 <= self.dt <= 5e-3, "1e-5 s <= dt <= 5e-3 s")
        need("iterations", 1 <= self.iterations <= 200, "1 <= iterations <= 200")
        need("substeps", 1 <= self.substeps <= 16, "1 <= substeps <= 16")
        for name in ("joint_correction", "contact_correction"):
            need(name, 0 < getattr(self, name) < 1, f"0 < {name} < 1")
        for name in (
            "ramp_time",
            "lift_speed",
            "lift_cap",
            "disturbance_period",
            "hold_margin",
            "fall_margin",
            "finger_density",
            "finger_depth",
            "belt_mass",
            "palm_gain_time",
            "max_palm_speed",
            "max_speed",
            "max_joint_gap",
            "max_penetration",
            "max_stop_violation",
            "settle_speed",
        ):
            need(name, getattr(self, name) > 0, f"{name} > 0")
        for name in (
            "tip_clearance",
            "palm_clearance",
            "hold_max",
            "settle_time",
            "c_F",
            "c_tau",
            "c_a",
            "c_alpha",
            "min_hold_height",
            "belt_drag",
            "friction_belt",
            "friction_finger",
            "friction_ground",
        ):
            need(name, getattr(self, name) >= 0, f"{name} >= 0")
        need("fall_margin", self.fall_margin >= self.hold_margin, "fall_margin >= hold_margin")
        need("palm_gain_time", self.palm_gain_time >= self.dt, "palm_gain_time >= dt")
        need("trace_every", self.trace_every >= 1, "trace_every >= 1")
        need("check_every", self.check_every >= 1, "check_every >= 1")
        need("friction_belt", self.friction_belt <= 10, "friction_belt <= 10")
        need("placement_offset", abs(self.placement_offset) <= 0.1, "|placement_offset| <= 0.1 m")

    def replace(self, **changes: Any) -> TrialProtocol:
        """A copy with some fields changed, validated again; unknown fields raise."""
        names = [f.name for f in fields(self)]
        for k in changes:
            if k not in names:
                raise UnknownKeyError("protocol field", k, names)
        return dataclasses.replace(self, **changes)

    def scale_friction(
        self,
        common: float = 1.0,
        friction_belt: float = 1.0,
        friction_finger: float = 1.0,
        friction_ground: float = 1.0,
    ) -> TrialProtocol:
        """A copy with contact frictions multiplied, validated again (domain randomization).

        Parameters
        ----------
        common : float
            Factor on all three coefficients, dimensionless, > 0.
        friction_belt, friction_finger, friction_ground : float
            Factors on one coefficient each (belt-object, finger and palm-object,
            ground-object), dimensionless; each coefficient becomes
            ``value * common * factor``.

        Raises
        ------
        ProtocolError
            A scaled coefficient outside its bound, naming the field.
        """
        factors = {"friction_belt": friction_belt, "friction_finger": friction_finger,
                   "friction_ground": friction_ground}  # fmt: skip
        return self.replace(**{k: getattr(self, k) * common * f for k, f in factors.items()})

    def shift_placement(self, offset: float) -> TrialProtocol:
        """A copy with the object's start position moved sideways by ``offset`` (m, + towards finger 1)."""
        return self.replace(placement_offset=self.placement_offset + offset)

    @property
    def physics_dt(self) -> float:
        """Pymunk's time step ``dt / substeps``, s."""
        return self.dt / self.substeps

    def reference(self) -> TrialProtocol:
        """The tighter solver settings a default-settings score is checked against.

        A quarter of the time step (of the trial loop and so of every Pymunk step)
        and five times the solver iterations, with the same correction of joints
        and contacts *per second* (the fraction removed per step is
        ``1 - (1 - c)**(1/4)`` of the quarter-length step). Every step-counted
        interval (checks, trace samples) is scaled so it covers the same time.

        The correction rate is kept, not raised: Pymunk removes position errors
        (penetration, joint stretch) at a rate per second that shapes how contacts
        respond to impacts and slips, so a different rate is a different contact
        model, not a finer solution of the same one (doubling it moved a study
        optimum's 50x30 box from 0.63 m to 0.09 m, see docs/simulation.md).
        Scores at these settings cost about eight times as much; they re-score a
        study's best designs and are the reference of ``bench/bench_convergence.py``.

        Returns
        -------
        TrialProtocol
        """
        return self.replace(
            dt=self.dt / 4,
            iterations=min(5 * self.iterations, 200),
            joint_correction=1.0 - (1.0 - self.joint_correction) ** 0.25,
            contact_correction=1.0 - (1.0 - self.contact_correction) ** 0.25,
            check_every=4 * self.check_every,
            trace_every=4 * self.trace_every,
            palm_gain_time=max(self.palm_gain_time, self.dt / 4),
        )

    def to_dict(self) -> dict[str, Any]:
        """All fields as a dict (SI)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrialProtocol:
        """Build a protocol from a mapping of field names; unknown keys raise."""
        names = [f.name for f in fields(cls)]
        for k in d:
            if k not in names:
                raise UnknownKeyError("protocol field", k, names)
        return cls(**d)
