"""The trial loop: the steps (:mod:`planar_sim.step`) between the checks, the phases, the checks, the result.

:func:`simulate` runs one trial (or, branching, one closing and one lift per seed) on an
:class:`~planar_sim.engine.Engine`. It computes the trial's constants once, then hands the
steps to :func:`planar_sim.step.loop_steps` (plain Python, or compiled by numba,
:mod:`planar_sim.jit`) from one check to the next, and between two calls it does what
needs Python or the engine's queries: the hold's end (the contacts, the lift's start and
its fork, :mod:`planar_sim.branch`), the ground test of an object near the ground, the
mode switches' records, the traces and the checks of the state (:mod:`planar_sim.checks`),
and at the end the outcome and the :class:`~planar_sim.result.TrialResult`.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from tendon_model._util import versions
from tendon_model.design import GripperDesign
from tendon_model.scalar import V_EPS, StepModel

from . import jit as _jit
from . import step as _step
from . import step_args as _args
from .branch import Branch, branch_lifts
from .checks import check_state
from .crawler import SliderLaw, belt_step
from .engine import Engine, EngineSettings
from .objects import ObjectSpec
from .protocol import TrialProtocol
from .result import TRACE_FIELDS, TrialResult
from .units import GRAVITY, KG, MM, NEWTON, NEWTON_METRE

__all__ = ["simulate", "package_versions"]

_PHASE_NAMES = ("closing", "hold", "lift")
_ENDED_BY = {_step.FELL: "fell", _step.CAP: "cap"}


def package_versions(engine: str = "pymunk") -> dict[str, str]:
    """Versions of Python, the engine's package (Pymunk or MuJoCo), NumPy and crawlergrip.

    Parameters
    ----------
    engine : str
        ``"pymunk"`` or ``"mujoco"``: which engine package is listed.
    """
    return versions(packages=(engine, "numpy", "crawlergrip"))


def simulate(
    design: GripperDesign,
    obj: ObjectSpec,
    P: TrialProtocol,
    seeds: list[int],
    trace: bool,
    model: StepModel,
    law: SliderLaw,
    eng: Engine,
    settings: EngineSettings,
    wall0: float,
    child: Branch | None,
) -> list[TrialResult]:
    """The trial loop; with ``child`` (branching) it forks at the lift start, one lift per seed.

    Parameters
    ----------
    design, obj, P
        The hand, the object and the protocol (SI).
    seeds : list of int
        The seed of the trial, or with ``child`` of each trial.
    trace : bool
        Record the time series.
    model : StepModel
        The design's step functions (:func:`tendon_model.scalar.step_model`).
    law : SliderLaw
        The design's slider law.
    eng : Engine
        The trial's world, as built.
    settings : EngineSettings
        The engine's settings (recorded in the result).
    wall0 : float
        ``time.perf_counter()`` at the trial's start, s.
    child : Branch or None
        Branch the lifts (:func:`planar_sim.branch.branch_lifts`) and get the child's pipe.

    Returns
    -------
    list of TrialResult
        One per seed (in a forked child: its own).
    """
    seed = seeds[0]
    branched: list[TrialResult] = []
    wall_shared = 0.0
    wall_own = wall0
    # The engine's bodies: their state is read after each step and their loads set before it,
    # through flat buffers (Pymunk: one Chipmunk call each way, planar_sim.world.BodyBatch).
    st = eng.state
    si = eng.state_index
    read_ob = (si("object", "x"), si("object", "y"))
    read_ob_v = (si("object", "vx"), si("object", "vy"))
    i_ob_angle = si("object", "angle")

    dt = P.dt
    n_ramp = int(round(P.ramp_time / dt))
    n_hold_max = int(round(P.hold_max / dt))
    n_settle = max(1, int(round(P.settle_time / dt)))
    th = design.theta_ofs
    blocked = P.crawler_blocked
    m_b = P.belt_mass
    # belt_update's constants, once per trial (its step is written out in the loop).
    bu = belt_step(law, m_b, P.belt_drag, dt)
    check_every = P.check_every
    trace_every = P.trace_every

    # Disturbance draws, made up front from the seeded generator (one per period of the longest lift).
    n_draw = int(math.ceil(P.lift_cap / P.lift_speed / P.disturbance_period)) + 2
    d_angle, d_sign = _disturbance_draws(seed, n_draw)
    if P.disturbance == "proportional":
        gF, gT = P.c_F, P.c_tau
    else:
        gF = obj.mass * P.c_a
        gT = eng.object_moment / (KG * MM * MM) * P.c_alpha if not P.static_object else 0.0
    n_lift_max = int(math.ceil(P.lift_cap / P.lift_speed / dt)) + 1
    v_lift = P.lift_speed * MM
    max_v = P.max_speed * MM
    max_gap = P.max_joint_gap * MM
    max_pen = P.max_penetration * MM
    stop_tol = P.max_stop_violation
    h_cap = P.lift_cap * MM
    mp_max = design.theta_M_max
    ip_max = design.theta_I_max
    # Bounding radius of the object about its centre, mm: its lowest point is above oy - r_obj.
    r_obj = max(math.hypot(x, y) for x, y in obj.outline()) * MM
    c = _args.constants(
        dt=dt,
        T_max=design.T_max,
        fixed=P.fixed_tension if P.fixed_tension is not None else 0.0,
        c1=th - math.pi / 2,  # alpha_P1 = c1 - theta_M1
        c2=1.5 * math.pi - th,  # alpha_P2 = c2 + theta_M2
        ctip=eng.tip_centre,  # mm from the IP
        rho=design.tip_radius * MM,
        s0=eng.belt_offset,
        m_b=m_b,
        mg_b=m_b * GRAVITY if P.gravity else 0.0,
        bu_c=bu.c,
        bu_r0=bu.thresholds[0],
        bu_r1=bu.thresholds[1],
        bu_r2=bu.thresholds[2],
        tip_target=eng.tip_target * MM,
        ff=1.0 if P.palm_feedforward else 0.0,
        k_fb=1.0 / P.palm_gain_time,
        v_fb_max=P.max_palm_speed * MM,
        settle=P.settle_speed,
        newton=NEWTON,
        newton_metre=NEWTON_METRE,
        mm=MM,
        v_lift=v_lift,
        fall2=(P.fall_margin * MM) ** 2,
        hold2=(P.hold_margin * MM) ** 2,
        r_obj=r_obj,
        h_cap=h_cap,
        gF=gF,
        gT=gT,
        f_sl=design.F_sl,
        v_eps=V_EPS,
        bu_den=bu.den,
        bu_s=bu.slopes,
        bu_o=bu.offsets,
        breaks=law.breaks,
    )
    ci = _args.int_constants(
        n_ramp=n_ramp,
        n_hold_max=n_hold_max,
        n_settle=n_settle,
        n_per_draw=max(1, int(round(P.disturbance_period / dt))),
        n_lift_max=n_lift_max,
        has_fixed=P.fixed_tension is not None,
        blocked=blocked,
        fric=design.has_friction,
        # Chipmunk moves the bodies before it applies a step's forces: the belt force then acts on
        # the slider end two position updates ahead; a velocities-first engine, one.
        tangential=P.belt_tip_tangential and not blocked,
        until_contact=P.palm_feedback_until_contact,
        movable=not P.static_object,
        has_ground=P.ground,
        positions_first=eng.positions_first,
        index=_args.engine_indices(si, eng.load_index),
    )
    terms = tuple(model.terms[n] for n in _step.MODEL_FUNCTIONS)

    # The loop's state (planar_sim.step_args.STATE), unpacked here and after every call of the loop.
    (
        theta_c, v_belt, T_s, T_m, v_palm, y_palm, piece, mode, n_quiet, feedback, j_draw, k_draw,
        fxd, fyd, tqd, score, left_ground, held, y_lift0, rel0x, rel0y, obj_y0,
        loM1, hiM1, loM2, hiM2, loI1, hiI1, loI2, hiI2,
    ) = _args.initial_state(eng.y_palm0 * MM, P.palm_feedback, th)  # fmt: skip

    mode_times: dict[str, float] = {}
    switches: list[tuple[float, str, str]] = []
    x_s_max = 0.0
    phase = 0  # 0 closing, 1 hold, 2 lift, 3 done
    k = 0
    k_phase = 0
    invalid = ""
    ended_by = ""
    contacts: list[str] = []
    forces: dict[str, float] = {}
    closing_time = 0.0
    rows: list[tuple] = []
    # Largest pivot gap (mm) and object penetration into the ground (mm) while the object was held.
    gap_held = 0.0
    pen_held = 0.0

    # The steps: compiled (planar_sim.jit) where it is on and applies, else the same code in Python.
    loop = _jit.compiled_loop(design, P, model, eng) if _jit.enabled() else None
    if loop is None:
        loop = _step.PythonLoop(model, eng, check_every)
    draws = loop.draws(d_angle, d_sign)
    # The state at the start is in ``st`` (the engine read it when it was built).
    while phase < 3:
        s = (
            theta_c, v_belt, T_s, T_m, v_palm, y_palm, piece, mode, n_quiet, feedback, j_draw, k_draw,
            fxd, fyd, tqd, score, left_ground, held, y_lift0, rel0x, rel0y, obj_y0,
            loM1, hiM1, loM2, hiM2, loI1, hiI1, loI2, hiI2,
        )  # fmt: skip
        k_end = (k // check_every + 1) * check_every
        before = mode
        out = loop.run(k, k_end, phase, k_phase, s, c, ci, draws, terms)
        k, phase, k_phase, status, capped, n_events, s, q = out
        (
            theta_c, v_belt, T_s, T_m, v_palm, y_palm, piece, mode, n_quiet, feedback, j_draw, k_draw,
            fxd, fyd, tqd, score, left_ground, held, y_lift0, rel0x, rel0y, obj_y0,
            loM1, hiM1, loM2, hiM2, loI1, hiI1, loI2, hiI2,
        ) = s  # fmt: skip
        for j in range(n_events):  # the slider's mode switches in these steps, recorded
            t_switch = int(loop.ev_k[j]) * dt
            old, new = _step.MODES[before], _step.MODES[int(loop.ev_m[j])]
            before = int(loop.ev_m[j])
            if new not in mode_times:
                mode_times[new] = t_switch
            if new == "c":
                x_s_max = law.x_max
            if len(switches) < 64:
                switches.append((t_switch, old, new))

        if status == _step.BOTTOM:  # in the lift, the object near the ground
            bottom = eng.object_bottom()
            if bottom > 2.0:
                left_ground = True
            elif left_ground and bottom < 0.5:
                phase, ended_by = 3, "ground"
            if phase == 2 and capped:
                phase, ended_by = 3, "cap"
        elif status in _ENDED_BY:
            ended_by = _ENDED_BY[status]
        elif status == _step.HOLD_END:
            closing_time = k * dt
            contacts, forces = eng.contacts()
            fingers = [name for name in contacts if name != "ground"]
            if not P.lift:
                phase, ended_by = 3, "no_lift"
            elif not fingers:
                phase, ended_by = 3, "not_grasped"
            else:
                phase, k_phase = 2, k
                k_draw, j_draw = k, 0
                y_lift0 = y_palm
                ox, oy = st[read_ob[0]], st[read_ob[1]]
                rel0x, rel0y = ox, oy - y_palm
                obj_y0 = oy
                eng.set_palm_velocity(v_lift)
                if child is not None:
                    # Everything so far is the same for every seed: fork the lifts here.
                    wall_shared = time.perf_counter() - wall0
                    seed, branched = branch_lifts(seeds, child)
                    d_angle, d_sign = _disturbance_draws(seed, n_draw)
                    draws = loop.draws(d_angle, d_sign)
                    wall_own = time.perf_counter()

        if k % check_every == 0 or phase == 3:
            qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, x0 = q
            ox, oy = st[read_ob[0]], st[read_ob[1]]
            vx, vy = st[read_ob_v[0]], st[read_ob_v[1]]
            x_s = law.position(x0)
            if x_s > x_s_max:
                x_s_max = x_s
            if trace and k % trace_every == 0:
                rows.append(
                    (k * dt, qM1, qI1, qM2, qI2, theta_c, x_s, T_m, T_s)
                    + (y_palm * 1e-3, ox * 1e-3, oy * 1e-3, st[i_ob_angle], _step.MODES[mode])
                )
            bad, gap, pen = check_state(
                ox,
                oy,
                vx,
                vy,
                max_v,
                loM1 if loM1 < loM2 else loM2,
                hiM1 - mp_max if hiM1 > hiM2 else hiM2 - mp_max,
                hiI1 - ip_max if hiI1 > hiI2 else hiI2 - ip_max,
                qM1,
                qI1,
                qM2,
                qI2,
                th,
                stop_tol,
                eng,
                max_gap,
                max_pen,
                dqM1,
                dqI1,
                dqM2,
                dqI2,
            )
            if held:
                if gap > gap_held:
                    gap_held = gap
                if pen > pen_held:
                    pen_held = pen
            if bad:
                invalid = f"{bad} ({_PHASE_NAMES[phase if phase < 3 else 2]}, t = {k * dt:.3f} s)"
                ended_by, phase = "invalid", 3
                break

    score_m = min(score * 1e-3, P.lift_cap)
    if invalid:
        outcome, score_m = "invalid", 0.0
    elif ended_by == "not_grasped":
        ox, oy = st[read_ob[0]], st[read_ob[1]]
        moved = math.hypot(ox, oy - obj.rest_height() * MM) * 1e-3
        outcome = "ejected" if moved > P.fall_margin else "dropped"
        score_m = 0.0
    elif ended_by != "no_lift" and score_m < P.min_hold_height:
        outcome = "dropped"
    else:
        outcome = "power" if any(name in ("palm", "PP1", "PP2") for name in contacts) else "pinch"
    if ended_by == "cap":
        score_m = P.lift_cap if score_m >= P.lift_cap - 2 * P.lift_speed * P.check_every * dt else score_m

    traces = None
    if trace:
        cols = list(zip(*rows, strict=False)) if rows else [[] for _ in TRACE_FIELDS]
        traces = {
            name: np.asarray(col, dtype=str if name == "mode" else float)
            for name, col in zip(TRACE_FIELDS, cols, strict=False)
        }
    out = TrialResult(
        lift_height=float(score_m),
        outcome=outcome,
        invalid_reason=invalid,
        ended_by=ended_by,
        mode_times=mode_times,
        joint_extremes={
            "theta_M1": (float(loM1), float(hiM1)),
            "theta_I1": (float(loI1), float(hiI1)),
            "theta_M2": (float(loM2), float(hiM2)),
            "theta_I2": (float(loI2), float(hiI2)),
        },
        max_joint_gap_held=float(gap_held * 1e-3),
        max_penetration_held=float(pen_held * 1e-3),
        mode_switches=switches,
        slider_travel=float(x_s_max),
        crawler_travel=float(theta_c),
        contacts=contacts,
        contact_forces=forces,
        closing_time=float(closing_time),
        steps=k,
        seed=seed,
        dt=dt,
        iterations=P.iterations if settings.name == "pymunk" else settings.iterations,
        versions=package_versions(settings.name),
        design=design.to_dict(),
        object=obj.to_dict(),
        protocol=P.to_dict(),
        traces=traces,
        wall_time=wall_shared + time.perf_counter() - wall_own,
        engine=settings.name,
        engine_settings={} if settings.name == "pymunk" else settings.to_dict(),
    )
    if child is None or child.pipe is not None:
        return [out]
    if not branched and len(seeds) > 1:
        # Ended before the lift: the seed never drew, every trial is this one.
        return [dataclasses.replace(out, seed=s) for s in seeds]
    return [*branched, out]


def _disturbance_draws(seed: int, n: int) -> tuple[list[float], list[float]]:
    """The lift's disturbance directions (rad) and torque signs, ``n`` of each, from the seed."""
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 2.0 * math.pi, n).tolist(), np.where(rng.random(n) < 0.5, -1.0, 1.0).tolist()
