"""One whole grasp trial: place, close with the tension ramp, hold, lift under disturbance.

:func:`run_trial` follows the paper's section IV-B as fixed by the project's
protocol (:class:`~planar_sim.protocol.TrialProtocol`):

1. The object rests on the ground centred under the palm; the hand is wide
   open with its lower fingertip ``tip_clearance`` above the ground (or its
   palm just above a tall object).
2. The motor tension ramps linearly from 0 to ``T_max``; the palm rises with
   feedback (and feed-forward of the tip's speed relative to the palm) so that
   the lower fingertip does not go below ``tip_clearance``; it never moves down.
3. Hold at ``T_max`` until the joints settle (at most ``hold_max``), then lift
   the palm at ``lift_speed`` while a force and a torque proportional to the
   lift height push the object's centre, redrawn every ``disturbance_period``.
4. The trial ends when the object moved ``fall_margin`` relative to the palm,
   touched the ground again, or the lift reached ``lift_cap``.

Every step the joint torques are those of :func:`tendon_model.scalar.scalar_model`
(eq. 1 for the tendon, the spring branch of eq. 7-10 and the damping), with
the joint angles and rates read from the bodies; the stops are constraints
(:mod:`planar_sim.hand`); the belt and slider are integrated as in
:mod:`planar_sim.crawler`.

The loop is written for speed (SPEC: Python attribute access dominates the
step cost): bound methods and constants are cached in locals, only the
quantities needed are read, and the checks run every ``check_every`` steps.
The state of all the bodies is read in one Chipmunk call after each step and
all the forces and torques are set in one before each Pymunk step
(:class:`~planar_sim.world.BodyBatch`: the same C accessors Pymunk's properties
call, so the same doubles); the rest goes through Chipmunk's C functions, and
the space is stepped the same way. :func:`~planar_sim.crawler.belt_update` is
written out in the loop with its per-trial constants computed once.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pickle
import sys
import time
import warnings
from collections.abc import Sequence
from operator import itemgetter
from typing import Any

import numpy as np
import pymunk
from pymunk._chipmunk_cffi import lib as _cp

from tendon_model._util import versions
from tendon_model.design import GripperDesign, named_design
from tendon_model.errors import ArgumentError, CrawlergripError
from tendon_model.scalar import V_EPS, scalar_model

from . import jit as _jit
from .crawler import SliderLaw, belt_step
from .objects import ObjectSpec, check_fits
from .protocol import TrialProtocol
from .result import TRACE_FIELDS, TrialResult
from .world import GRAVITY, KG, MM, NEWTON, NEWTON_METRE, BodyBatch, World, build_world

__all__ = ["run_trial", "run_trials", "package_versions", "check_seed", "can_branch", "SimulationError"]

_MODE_OF_PIECE = ("a", "a", "b", "c")
_MODE_OF_CODE = ("a", "b", "c")  # the compiled loop's codes of the modes (planar_sim.jit)
_MODE_CODE = {m: i for i, m in enumerate(_MODE_OF_CODE)}
_isfinite = math.isfinite


class SimulationError(RuntimeError):
    """A trial could not be simulated for a reason of the machine, not of the input (a lost branch)."""


_PIVOT_NAMES = ("MP1", "IP1", "MP2", "IP2")
_PHASE_NAMES = ("closing", "hold", "lift")


def package_versions() -> dict[str, str]:
    """Versions of Python, Pymunk, NumPy and crawlergrip (collected once per process)."""
    return versions(packages=("pymunk", "numpy", "crawlergrip"))


def check_seed(seed: Any) -> int:
    """A trial seed as an int, or a :class:`~tendon_model.errors.ArgumentError` naming ``seed``.

    Parameters
    ----------
    seed : int
        An integer >= 0 (a float with no fractional part, e.g. ``3.0``, is
        accepted; bools, NaN, infinities and fractional floats are not).

    Returns
    -------
    int
    """
    bound = "seed >= 0 (an integer)"
    if isinstance(seed, (bool, np.bool_)):
        raise ArgumentError("seed", seed, bound)
    if isinstance(seed, (int, np.integer)):
        value = int(seed)
    elif isinstance(seed, (float, np.floating)) and math.isfinite(seed) and float(seed).is_integer():
        value = int(seed)
    else:
        raise ArgumentError("seed", seed, bound)
    if value < 0:
        raise ArgumentError("seed", seed, bound)
    return value


def _as_design(design: GripperDesign | str) -> GripperDesign:
    return design if isinstance(design, GripperDesign) else named_design(design)


def _contacts(world: World) -> tuple[list[str], dict[str, float]]:
    """Hand parts touching the object now and their normal forces (N), sorted by name."""
    links = world.hand.shape_link
    own = set(world.shapes)
    forces: dict[str, float] = {}
    dt = world.space.current_time_step or 1.0

    def visit(arb: pymunk.Arbiter) -> None:
        a, b = arb.shapes
        other = b if a in own else a
        name = links.get(other)
        if name is None:
            return
        n = arb.normal
        j = arb.total_impulse
        f = abs(j.x * n.x + j.y * n.y) / dt / NEWTON
        forces[name] = forces.get(name, 0.0) + f

    for body in world.bodies:  # a sheet's segments too
        body.each_arbiter(visit)
    names = sorted(forces)
    return names, {k: forces[k] for k in names}


def run_trial(
    design: GripperDesign | str,
    obj: ObjectSpec | str,
    protocol: TrialProtocol | None = None,
    seed: int = 0,
    trace: bool = False,
) -> TrialResult:
    """Simulate one grasp trial.

    Parameters
    ----------
    design : GripperDesign or str
        The hand (SI), or a name/path for :func:`tendon_model.design.named_design`.
    obj : ObjectSpec or str
        The object, or a spec string (``"box:50x10"``, ``"cyl:20"``, ``"poly:..."``, mm).
    protocol : TrialProtocol, optional
        How the trial runs (default: ``TrialProtocol()``).
    seed : int
        Seed of the disturbance (numpy Generator). Same inputs, same result, bit for bit.
    trace : bool
        Record time series (every ``protocol.trace_every`` steps) for plots and animations.

    Returns
    -------
    TrialResult

    Raises
    ------
    ArgumentError
        ``seed`` is not an integer >= 0 (see :func:`check_seed`).
    CrawlergripError
        The object is wider than the design's open hand (:func:`planar_sim.objects.check_fits`:
        the fingertips would start inside it), or ``design.literal_stopper`` is True: the
        simulator enforces the parallel-link stopper as a physical constraint (a rotary limit joint),
        so the literal reading of eq. 8 (a torque pushing the joint further
        past the stop) cannot be simulated; it exists in :mod:`tendon_model` only.
    """
    return _run(design, obj, protocol, [check_seed(seed)], trace, branch=False)[0]


def can_branch() -> bool:
    """Whether :func:`run_trials` can branch the lifts in this process.

    Branching forks the process at the lift start (``os.fork``), so it runs on
    Linux only (macOS forbids forking once its system frameworks are loaded;
    Windows has no fork). Elsewhere :func:`run_trials` runs each trial whole:
    the same results, only slower.

    Other threads of the process (a progress bar's monitor, a study worker's
    parent watch) do not prevent it: the forked child runs only the simulation
    and writes its result to a pipe, and takes no lock those threads could hold.

    Returns
    -------
    bool
    """
    return sys.platform.startswith("linux") and hasattr(os, "fork")


def run_trials(
    design: GripperDesign | str,
    obj: ObjectSpec | str,
    protocol: TrialProtocol | None = None,
    seeds: Sequence[int] = (0,),
    trace: bool = False,
    branch: bool = True,
) -> list[TrialResult]:
    """Simulate one trial per seed of the same design, object and protocol, sharing the closing.

    The seed draws only the lift's disturbance, so the closing and the hold of
    every trial are the same computation. With ``branch`` they run once: at the
    lift start the process forks one child per seed but the last, each child
    simulates its own lift and sends its result back, and this process goes on
    with the last seed. A fork copies the whole state of the simulation,
    Chipmunk's cached contact impulses included (which a copy of the Pymunk
    space does not carry), so each result equals :func:`run_trial` with that
    seed bit for bit, apart from ``wall_time`` (the closing's time plus the
    trial's own lift). The children run one after the other.

    Parameters
    ----------
    design : GripperDesign or str
        The hand (SI), or a name/path for :func:`tendon_model.design.named_design`.
    obj : ObjectSpec or str
        The object, or a spec string (mm).
    protocol : TrialProtocol, optional
        How the trials run (default: ``TrialProtocol()``).
    seeds : sequence of int
        One trial per seed (integers >= 0), in this order.
    trace : bool
        Record time series (see :func:`run_trial`).
    branch : bool
        Share the closing (default). Without it, or where :func:`can_branch` is
        False, each trial runs whole.

    Returns
    -------
    list of TrialResult
        One per seed, in the order of ``seeds``.

    Raises
    ------
    ArgumentError, CrawlergripError
        As :func:`run_trial`; ``seeds`` empty.
    SimulationError
        A branch's child process died without a result.
    """
    seeds = [check_seed(s) for s in seeds]
    if not seeds:
        raise ArgumentError("seeds", seeds, "at least one seed")
    return _run(design, obj, protocol, seeds, trace, branch=branch and len(seeds) > 1 and can_branch())


def _run(
    design: GripperDesign | str,
    obj: ObjectSpec | str,
    protocol: TrialProtocol | None,
    seeds: list[int],
    trace: bool,
    branch: bool,
) -> list[TrialResult]:
    """Checks and set-up shared by :func:`run_trial` and :func:`run_trials`."""
    design = _as_design(design)
    if design.literal_stopper:
        raise CrawlergripError(
            "literal_stopper=True cannot be simulated: the simulator enforces the parallel-link stopper "
            "as a physical constraint (a rotary limit joint); the literal reading of eq. 8 exists in "
            "tendon_model only (tendon_model.symbolic.Variant)"
        )
    obj = check_fits(design, obj)
    P = protocol if protocol is not None else TrialProtocol()
    if not isinstance(P, TrialProtocol):
        raise TypeError(f"protocol must be a TrialProtocol, got {type(P).__name__}")
    if not branch:
        return [_run_whole(design, obj, P, s, trace) for s in seeds]
    wall0 = time.perf_counter()
    model = scalar_model(design)
    law = SliderLaw.from_design(design)
    world = build_world(design, obj, P)
    child = _Branch()
    try:
        out = _simulate(design, obj, P, seeds, trace, model, law, world, wall0, child)
    except BaseException as e:
        if child.pipe is not None:
            _child_exit(child.pipe, e)
        raise
    if child.pipe is not None:
        _child_exit(child.pipe, out[0])
    return out


def _run_whole(
    design: GripperDesign, obj: ObjectSpec, P: TrialProtocol, seed: int, trace: bool
) -> TrialResult:
    wall0 = time.perf_counter()
    model = scalar_model(design)
    law = SliderLaw.from_design(design)
    world = build_world(design, obj, P)
    return _simulate(design, obj, P, [seed], trace, model, law, world, wall0, None)[0]


class _Branch:
    """Set in a forked child: the pipe its result goes to."""

    pipe: int | None = None


def _child_exit(pipe: int, payload: Any) -> None:
    """End a forked child: send its result (or its exception) to the parent, never return."""
    code = 0
    try:
        try:
            data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as e:  # an exception that does not pickle
            data = pickle.dumps(SimulationError(f"lift branch failed: {type(payload).__name__}: {e}"))
            code = 1
        with os.fdopen(pipe, "wb") as f:
            f.write(data)
    except BaseException:
        code = 2
    finally:
        os._exit(code)


def _branch_lifts(seeds: list[int], child: _Branch) -> tuple[int, list[TrialResult]]:
    """Fork at the lift start: one child per seed but the last, run one after the other.

    Returns the seed this process goes on with and, in the parent, the children's results
    in the order of their seeds (in a child: its own seed and an empty list).
    """
    done: list[TrialResult] = []
    for s in seeds[:-1]:
        r, w = os.pipe()
        with warnings.catch_warnings():
            # Python >= 3.12 warns of fork in a multi-threaded process in general; the child
            # here touches no lock another thread could hold (see can_branch).
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
        if pid == 0:  # the child: simulate the lift of seed s
            os.close(r)
            child.pipe = w
            return s, []
        os.close(w)
        with os.fdopen(r, "rb") as f:
            data = f.read()
        _, status = os.waitpid(pid, 0)
        if not data:
            raise SimulationError(f"the lift branch of seed {s} died without a result (wait status {status})")
        payload = pickle.loads(data)
        if isinstance(payload, BaseException):
            raise payload
        done.append(payload)
    return seeds[-1], done


def _simulate(
    design: GripperDesign,
    obj: ObjectSpec,
    P: TrialProtocol,
    seeds: list[int],
    trace: bool,
    model: Any,
    law: SliderLaw,
    world: World,
    wall0: float,
    child: _Branch | None,
) -> list[TrialResult]:
    """The trial loop; with ``child`` (branching) it forks at the lift start, one lift per seed."""
    seed = seeds[0]
    branched: list[TrialResult] = []
    wall_shared = 0.0
    wall_own = wall0
    hand = world.hand
    space = world.space
    pp1, dp1, pp2, dp2, belt, palm = hand.pp1, hand.dp1, hand.pp2, hand.dp2, hand.belt, hand.palm
    ob = world.body
    oshape = world.shape
    # Every body's state is read in one Chipmunk call after each step and every force and torque
    # set in one before it (BodyBatch: the same C accessors Pymunk's properties call, in C). The
    # rest goes through Chipmunk's own functions on the raw pointers, and the space is stepped so.
    batch = BodyBatch(space, (pp1, dp1, pp2, dp2, belt, palm, ob))
    st = batch.state
    ld = batch.load
    each = batch.each
    g_fn, g_data, g_arr = batch.get_fn, batch.get_data, batch.get_arr
    s_fn, s_data, s_arr = batch.set_fn, batch.set_data, batch.set_arr
    si = batch.state_index
    li = batch.load_index
    # What every step reads: the finger angles and rates, the position of DP2.
    read_joints = itemgetter(
        *(si(b, f) for f in ("angle", "w") for b in (pp1, dp1, pp2, dp2)), si(dp2, "x"), si(dp2, "y")
    )
    read_belt = itemgetter(
        si(belt, "x"), si(belt, "y"), si(belt, "vx"), si(belt, "vy"), si(dp2, "vx"), si(dp2, "vy")
    )
    i_y_dp1, i_vy_dp1, i_vy_dp2 = si(dp1, "y"), si(dp1, "vy"), si(dp2, "vy")
    read_ob = itemgetter(si(ob, "x"), si(ob, "y"))
    read_ob_v = itemgetter(si(ob, "vx"), si(ob, "vy"))
    j_pp1, j_dp1, j_pp2, j_dp2 = (li(b, "torque") for b in (pp1, dp1, pp2, dp2))
    j_bx, j_by, j_dx, j_dy = li(belt, "fx"), li(belt, "fy"), li(dp2, "fx"), li(dp2, "fy")
    j_ox, j_oy, j_ot = li(ob, "fx"), li(ob, "fy"), li(ob, "torque")
    set_p = _cp.cpBodySetPosition
    set_v = _cp.cpBodySetVelocity
    space_step = _cp.cpSpaceStep
    c_space = space._space
    c_belt, c_palm = belt._body, palm._body
    act = model.actuation
    pas = model.passive
    x_t_of = model.x_t
    # Transmission friction (tendon_model does the arithmetic; only when a constant is non-zero).
    fric, act_f, f_sl, v_eps = model.has_friction, model.actuation_friction, model.F_sl, V_EPS
    sin, cos = math.sin, math.cos
    newton, newton_metre = NEWTON, NEWTON_METRE

    dt = P.dt
    n_sub = P.substeps
    h_sub = dt / n_sub  # Pymunk's step: the controller runs every dt, the solver every h_sub
    more_substeps = range(n_sub - 1)
    n_ramp = int(round(P.ramp_time / dt))
    n_hold_max = int(round(P.hold_max / dt))
    n_settle = max(1, int(round(P.settle_time / dt)))
    T_max = design.T_max
    fixed = P.fixed_tension
    th = design.theta_ofs
    c1 = th - math.pi / 2  # alpha_P1 = c1 - theta_M1
    c2 = 1.5 * math.pi - th  # alpha_P2 = c2 + theta_M2
    ctip = hand.tip_centre  # mm from the IP
    rho = design.tip_radius * MM
    s0 = hand.belt_offset
    blocked = P.crawler_blocked
    m_b = P.belt_mass
    b_c = P.belt_drag
    mg_b = m_b * GRAVITY if P.gravity else 0.0
    # belt_update's constants, once per trial (its step is written out in the loop below).
    bu_c, (bu_r0, bu_r1, bu_r2), bu_den, bu_s, bu_o = belt_step(law, m_b, b_c, dt)
    feedback = P.palm_feedback
    movable = not P.static_object
    until_contact = P.palm_feedback_until_contact
    tangential = P.belt_tip_tangential and not blocked
    arc = hand.belt_arc
    oquery = oshape.point_query
    links = hand.shape_link
    tip_target = world.tip_target * MM
    ff = 1.0 if P.palm_feedforward else 0.0
    v_palm = 0.0
    k_fb = 1.0 / P.palm_gain_time
    v_fb_max = P.max_palm_speed * MM
    check_every = P.check_every
    trace_every = P.trace_every
    settle = P.settle_speed

    # Disturbance draws, made up front from the seeded generator (one per period of the longest lift).
    n_draw = int(math.ceil(P.lift_cap / P.lift_speed / P.disturbance_period)) + 2
    d_angle, d_sign = _disturbance_draws(seed, n_draw)
    if P.disturbance == "proportional":
        gF, gT = P.c_F, P.c_tau
    else:
        gF = obj.mass * P.c_a
        gT = ob.moment / (KG * MM * MM) * P.c_alpha if not P.static_object else 0.0
    n_per_draw = max(1, int(round(P.disturbance_period / dt)))
    k_draw = j_draw = 0  # the lift step of the next draw, and its index

    theta_c = 0.0
    v_belt = 0.0
    T_s = 0.0
    piece = 0
    mode = "a"
    mode_times: dict[str, float] = {}
    switches: list[tuple[float, str, str]] = []
    x_s_max = 0.0
    y_palm = world.y_palm0 * MM
    phase = 0  # 0 closing, 1 hold, 2 lift, 3 done
    n_quiet = 0
    k = 0
    k_phase = 0
    invalid = ""
    ended_by = ""
    score = 0.0
    contacts: list[str] = []
    forces: dict[str, float] = {}
    closing_time = 0.0
    y_lift0 = 0.0
    rel0x = rel0y = 0.0
    obj_y0 = 0.0
    left_ground = False
    rows: list[tuple] = []
    fxd = fyd = tqd = 0.0
    n_lift_max = int(math.ceil(P.lift_cap / P.lift_speed / dt)) + 1
    v_lift = P.lift_speed * MM
    max_v = P.max_speed * MM
    max_gap = P.max_joint_gap * MM
    max_pen = P.max_penetration * MM
    stop_tol = P.max_stop_violation
    fall2 = (P.fall_margin * MM) ** 2
    hold2 = (P.hold_margin * MM) ** 2
    pivots = hand.pivots
    c_pivots = [(parent._body, tuple(anchor), child._body) for parent, anchor, child in pivots]
    c_ground_shape = oshape._shape if world.ground is not None else None
    has_ground = world.ground is not None
    h_cap = P.lift_cap * MM
    mode_of_piece = _MODE_OF_PIECE
    T_m = 0.0
    # Extreme joint angles over the trial (rad), tracked every step so a transient is not missed.
    loM1 = hiM1 = loM2 = hiM2 = 0.0
    loI1 = hiI1 = loI2 = hiI2 = th
    mp_max = design.theta_M_max
    ip_max = design.theta_I_max
    # Largest pivot gap (mm) and object penetration into the ground (mm) while the object was held.
    gap_held = 0.0
    pen_held = 0.0
    held = False
    # Bounding radius of the object about its centre, mm: its lowest point is above oy - r_obj.
    r_obj = max(math.hypot(x, y) for x, y in obj.outline()) * MM

    # The compiled loop (planar_sim.jit, opt-in): the steps between checks in one numba kernel.
    kernel = None
    if _jit.enabled():
        loop_constants = (dt, h_sub, T_max, c1, c2, s0, m_b, bu_c, mg_b, ctip, rho, tip_target, k_fb, ff)
        loop_constants += (v_fb_max, newton, newton_metre, n_ramp, settle, n_settle, n_hold_max)
        kernel, _ = _jit.loop_kernel(
            design, P, model, batch, world, loop_constants, ((bu_r0, bu_r1, bu_r2), bu_den, bu_s, bu_o)
        )

    made = False  # a step the compiled kernel made and handed back for its tests
    g_arr.num = 0
    each(c_space, g_fn, g_data)  # the state at the start
    while phase < 3:
        if kernel is not None and (k_stop := kernel.stop(k, phase)) > k:
            # The steps between checks compiled (bit for bit the lines below). The kernel stops
            # before a step the loop makes itself (a check, a phase's end) and hands back, made,
            # a lift step whose object test needs the loop (the object falling, or near the ground).
            if phase == 2 and kernel.lift_of is not d_angle:
                kernel.start_lift(
                    (v_lift, fall2, hold2, r_obj, float(has_ground), float(movable), gF, gT, n_per_draw)
                    + (n_lift_max, h_cap, y_lift0, rel0x, rel0y, obj_y0),
                    d_angle,
                    d_sign,
                )
            kernel.fv[:] = (theta_c, v_belt, T_s, v_palm, y_palm, T_m)
            kernel.iv[:4] = (piece, _MODE_CODE[mode], 0, n_quiet)
            kernel.iv[6:] = (j_draw, k_draw)
            kernel.ext[:] = (loM1, hiM1, loM2, hiM2, loI1, hiI1, loI2, hiI2)
            kernel.lv[:] = (fxd, fyd, tqd, score, float(left_ground))
            k_py, made = kernel.run(phase, k_phase, k, k_stop)
            theta_c, v_belt, T_s, v_palm, y_palm, T_m = kernel.fv.tolist()  # Python floats, same bits
            piece, _, n_events, n_quiet, _, _, j_draw, k_draw = kernel.iv.tolist()
            loM1, hiM1, loM2, hiM2, loI1, hiI1, loI2, hiI2 = kernel.ext.tolist()
            fxd, fyd, tqd, score, on_ground = kernel.lv.tolist()
            left_ground = bool(on_ground)
            for j in range(n_events):
                new = _MODE_OF_CODE[int(kernel.ev_m[j])]
                mode, x_s_max = _switch_mode(
                    mode_times, switches, int(kernel.ev_k[j]) * dt, mode, new, x_s_max, law
                )
            k = k_py
            if made:  # the handed-over step's angles, rates and x_t, for its tests below
                qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, x0 = kernel.qout.tolist()
        if not made:
            aP1, aD1, aP2, aD2, wP1, wD1, wP2, wD2, p2x, p2y = read_joints(st)
            qM1 = c1 - aP1
            qI1 = aP1 - aD1
            qM2 = aP2 - c2
            qI2 = aD2 - aP2
            dqM1 = -wP1
            dqI1 = wP1 - wD1
            dqM2 = wP2
            dqI2 = wD2 - wP2
            if qM1 > hiM1:
                hiM1 = qM1
            elif qM1 < loM1:
                loM1 = qM1
            if qM2 > hiM2:
                hiM2 = qM2
            elif qM2 < loM2:
                loM2 = qM2
            if qI1 > hiI1:
                hiI1 = qI1
            elif qI1 < loI1:
                loI1 = qI1
            if qI2 > hiI2:
                hiI2 = qI2
            elif qI2 < loI2:
                loI2 = qI2

            if phase == 0:
                T_m = fixed if fixed is not None else T_max * (k / n_ramp if k < n_ramp else 1.0)

            # Belt: add this step's slide to theta_c and put the belt body back on its place.
            cd = cos(aD2)
            sd = sin(aD2)
            if blocked:
                x0 = x_t_of(qM2, qI2, theta_c)
                xn = x_t_of(qM2 + dt * dqM2, qI2 + dt * dqI2, theta_c)
                piece = law.piece(xn)
                T_s = law.slopes[piece] * xn + law.offsets[piece]
            else:
                pbx, pby, vbx, vby, vdx, vdy = read_belt(st)
                nx = p2x + s0 * cd
                ny = p2y + s0 * sd
                theta_c -= ((pbx - nx) * cd + (pby - ny) * sd) * 1e-3
                set_p(c_belt, (nx, ny))
                # Both centres lie on the DP axis, so the DP's turning adds nothing along it.
                v_belt = -((vbx - vdx) * cd + (vby - vdy) * sd) * 1e-3
                # Pymunk moves positions with the current velocities before it applies this
                # step's forces, so the belt force acts on x_t two position updates ahead.
                x0 = x_t_of(qM2, qI2, theta_c)
                x1 = x_t_of(qM2 + dt * dqM2, qI2 + dt * dqI2, theta_c)
                w = (x1 - x0) / dt
                if fric:  # belt drive a_m*T_m - a_s*T_s less the slider's smoothed Coulomb force in mode b
                    a_m, a_s = act_f(qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, v_belt, T_m, T_s)[5:]
                    fs = f_sl * math.tanh((w + v_belt) / v_eps) if mode == "b" else 0.0
                    drive = (T_m * a_m) / a_s - fs
                else:
                    fs = 0.0
                    drive = T_m
                # belt_update(law, x1 + dt*v_belt, v_belt, w, drive, m_b, b_c, dt), written out.
                xt = x1 + dt * v_belt
                rhs = drive + m_b * v_belt / dt + bu_c * (xt / dt + w)
                piece = 0 if rhs <= bu_r0 else 1 if rhs <= bu_r1 else 2 if rhs < bu_r2 else 3
                x_new = (rhs - bu_o[piece]) / bu_den[piece]
                v_new = (x_new - xt) / dt - w
                T_s = bu_s[piece] * x_new + bu_o[piece]
                if fric:
                    T_s += fs
                F = (m_b * (v_new - v_belt) / dt - mg_b * sd) * newton
                fx = -F * cd
                fy = -F * sd
                ld[j_bx] = fx
                ld[j_by] = fy
                ld[j_dx] = -fx
                ld[j_dy] = -fy
                if tangential:
                    arc.surface_velocity = _tip_surface_velocity(
                        oquery, p2x + ctip * cd, p2y + ctip * sd, cd, sd, v_belt * MM
                    )

            if fric:
                tM1, tI1, tM2, tI2 = act_f(qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, v_belt, T_m, T_s)[:4]
            else:
                tM1, tI1, tM2, tI2, _tc = act(qM1, qI1, qM2, qI2, T_m, T_s)
            pM1, pI1, pM2, pI2 = pas(qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2)
            QM1 = tM1 + pM1
            QI1 = tI1 + pI1
            QM2 = tM2 + pM2
            QI2 = tI2 + pI2
            ld[j_pp1] = (QI1 - QM1) * newton_metre
            ld[j_dp1] = -QI1 * newton_metre
            ld[j_pp2] = (QM2 - QI2) * newton_metre
            ld[j_dp2] = QI2 * newton_metre

            if piece != 1 and mode_of_piece[piece] != mode:
                mode, x_s_max = _switch_mode(
                    mode_times, switches, k * dt, mode, mode_of_piece[piece], x_s_max, law
                )

            if phase < 2:
                if feedback and until_contact and any(_touches_hand(b, links) for b in world.bodies):
                    # Opt-in: the feedback ends at the first hand-object contact; the palm holds its height.
                    feedback = False
                    set_v(c_palm, (0.0, 0.0))
                    v_palm = 0.0
                if feedback:
                    # Lower tip and its vertical speed relative to the palm (what the joints do to it):
                    # the palm cancels that speed and corrects the height error with time constant
                    # palm_gain_time, so the tip holds its height instead of sagging onto the ground.
                    y1 = st[i_y_dp1] + ctip * sin(aD1)
                    y2 = p2y + ctip * sd
                    if y1 <= y2:
                        low = y1 - rho
                        v_rel = st[i_vy_dp1] + wD1 * ctip * cos(aD1) - v_palm
                    else:
                        low = y2 - rho
                        v_rel = st[i_vy_dp2] + wD2 * ctip * cd - v_palm
                    v = (tip_target - low) * k_fb - v_rel * ff
                    v = 0.0 if v < 0.0 else (v_fb_max if v > v_fb_max else v)
                    set_v(c_palm, (0.0, v))
                    v_palm = v
                    y_palm += v * dt
            else:
                if k == k_draw:  # a new draw every n_per_draw steps of the lift
                    a = d_angle[j_draw]
                    fxd = gF * cos(a) * newton
                    fyd = gF * sin(a) * newton
                    tqd = gT * d_sign[j_draw] * newton_metre
                    j_draw += 1
                    k_draw += n_per_draw
                if movable:
                    h_m = (y_palm - y_lift0) * 1e-3
                    ld[j_ox] = fxd * h_m
                    ld[j_oy] = fyd * h_m
                    ld[j_ot] = tqd * h_m
                y_palm += v_lift * dt

            # Pymunk clears forces and torques after every step: this dt's values are set before each.
            s_arr.num = 0
            each(c_space, s_fn, s_data)
            space_step(c_space, h_sub)
            for _ in more_substeps:
                s_arr.num = 0
                each(c_space, s_fn, s_data)
                space_step(c_space, h_sub)
            g_arr.num = 0
            each(c_space, g_fn, g_data)
            k += 1
        made = False

        if phase == 2:
            # Every step, so the trial ends at the step the object leaves the hand: nothing that
            # happens after (a finger snapping shut on nothing) can void a score already earned.
            ox, oy = read_ob(st)
            dxr = ox - rel0x
            dyr = (oy - y_palm) - rel0y
            d2 = dxr * dxr + dyr * dyr
            h = y_palm - y_lift0
            held = d2 <= hold2
            if held:
                lifted = oy - obj_y0
                cand = lifted if lifted < h else h
                if cand > score:
                    score = cand
            if d2 > fall2:
                phase, ended_by = 3, "fell"
            elif oy - r_obj >= 2.0:
                left_ground = True
            elif has_ground:
                bottom = oshape.bb.bottom
                if bottom > 2.0:
                    left_ground = True
                elif left_ground and bottom < 0.5:
                    phase, ended_by = 3, "ground"
            if phase == 2 and (k - k_phase >= n_lift_max or h >= h_cap):
                phase, ended_by = 3, "cap"
        elif phase == 1:
            if abs(dqM1) < settle and abs(dqI1) < settle and abs(dqM2) < settle and abs(dqI2) < settle:
                n_quiet += 1
            else:
                n_quiet = 0
            if n_quiet >= n_settle or k - k_phase >= n_hold_max:
                closing_time = k * dt
                contacts, forces = _contacts(world)
                fingers = [c for c in contacts if c != "ground"]
                if not P.lift:
                    phase, ended_by = 3, "no_lift"
                elif not fingers:
                    phase, ended_by = 3, "not_grasped"
                else:
                    phase, k_phase = 2, k
                    k_draw, j_draw = k, 0
                    y_lift0 = y_palm
                    ox, oy = read_ob(st)
                    rel0x, rel0y = ox, oy - y_palm
                    obj_y0 = oy
                    palm.velocity = (0.0, v_lift)
                    if child is not None:
                        # Everything so far is the same for every seed: fork the lifts here.
                        wall_shared = time.perf_counter() - wall0
                        seed, branched = _branch_lifts(seeds, child)
                        d_angle, d_sign = _disturbance_draws(seed, n_draw)
                        wall_own = time.perf_counter()
        elif phase == 0 and k >= n_ramp:
            phase, k_phase = 1, k
            T_m = fixed if fixed is not None else T_max

        if k % check_every == 0 or phase == 3:
            ox, oy = read_ob(st)
            vx, vy = read_ob_v(st)
            x_s = law.position(x0)
            if x_s > x_s_max:
                x_s_max = x_s
            if trace and k % trace_every == 0:
                rows.append(
                    (
                        k * dt,
                        qM1,
                        qI1,
                        qM2,
                        qI2,
                        theta_c,
                        x_s,
                        T_m,
                        T_s,
                        y_palm * 1e-3,
                        ox * 1e-3,
                        oy * 1e-3,
                        ob.angle,
                        mode,
                    )
                )
            bad, gap, pen = _check(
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
                pivots,
                c_pivots,
                max_gap,
                c_ground_shape,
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
        ox, oy = ob.position
        moved = math.hypot(ox, oy - obj.rest_height() * MM) * 1e-3
        outcome = "ejected" if moved > P.fall_margin else "dropped"
        score_m = 0.0
    elif ended_by != "no_lift" and score_m < P.min_hold_height:
        outcome = "dropped"
    else:
        outcome = "power" if any(c in ("palm", "PP1", "PP2") for c in contacts) else "pinch"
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
        iterations=P.iterations,
        versions=package_versions(),
        design=design.to_dict(),
        object=obj.to_dict(),
        protocol=P.to_dict(),
        traces=traces,
        wall_time=wall_shared + time.perf_counter() - wall_own,
    )
    if child is None or child.pipe is not None:
        return [out]
    if not branched and len(seeds) > 1:
        # Ended before the lift: the seed never drew, every trial is this one.
        return [dataclasses.replace(out, seed=s) for s in seeds]
    return [*branched, out]


def _switch_mode(
    mode_times: dict[str, float],
    switches: list[tuple[float, str, str]],
    t: float,
    mode: str,
    new: str,
    x_s_max: float,
    law: SliderLaw,
) -> tuple[str, float]:
    """Record a switch of the slider mode at ``t`` (s); returns the new mode and the slider's peak travel."""
    if new not in mode_times:
        mode_times[new] = t
    if new == "c":
        x_s_max = law.x_max
    if len(switches) < 64:
        switches.append((t, mode, new))
    return new, x_s_max


def _disturbance_draws(seed: int, n: int) -> tuple[list[float], list[float]]:
    """The lift's disturbance directions (rad) and torque signs, ``n`` of each, from the seed."""
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 2.0 * math.pi, n).tolist(), np.where(rng.random(n) < 0.5, -1.0, 1.0).tolist()


def _tip_surface_velocity(
    query: Any, cx: float, cy: float, cd: float, sd: float, v: float
) -> tuple[float, float]:
    """Surface velocity (world axes, mm/s) of the belt's tip circle for a tangential belt.

    The belt body carries the tip circle at ``v`` (mm/s, towards the palm positive) along the DP
    axis; the belt itself runs round the arc from the outer side to the inner face. At the point
    of the circle facing the object (angle ``phi`` from the DP axis towards the inner face, clamped
    to +-90 deg) the body's motion has the tangential part ``v*sin(phi)``; the missing
    ``v*(1 - sin(phi))`` is returned along the arc's tangent. ``query`` is the object shape's
    ``point_query``, ``(cx, cy)`` the circle centre (mm), ``(cd, sd)`` the DP direction.
    """
    g = query((cx, cy)).gradient  # unit, from the object's nearest point towards the centre
    ux, uy = -g.x, -g.y
    ul_x = ux * cd + uy * sd  # towards the object, in the DP frame (x along the DP, y inner side)
    ul_y = uy * cd - ux * sd
    if ul_x < 0.0:
        ul_x, ul_y = 0.0, (1.0 if ul_y >= 0.0 else -1.0)
    s = v * (1.0 - ul_y)
    tx, ty = -ul_y * s, ul_x * s  # the arc's tangent (counter-clockwise in the DP frame), scaled
    return (tx * cd - ty * sd, tx * sd + ty * cd)


def _touches_hand(body: pymunk.Body, links: dict) -> bool:
    """True when any hand shape (a key of ``links``) is in contact with ``body`` now."""
    found = False

    def visit(arb: pymunk.Arbiter) -> None:
        nonlocal found
        a, b = arb.shapes
        if a in links or b in links:
            found = True

    body.each_arbiter(visit)
    return found


def _check(
    ox: float,
    oy: float,
    vx: float,
    vy: float,
    max_v: float,
    mp_low: float,
    mp_over: float,
    ip_over: float,
    qM1: float,
    qI1: float,
    qM2: float,
    qI2: float,
    th: float,
    stop_tol: float,
    pivots: list,
    c_pivots: list,
    max_gap: float,
    c_ground_shape: Any,
    max_pen: float,
    *dq: float,
) -> tuple[str, float, float]:
    """Why the state is unphysical ("" if it is not), the largest pivot gap and the penetration.

    Pymunk units (mm). ``mp_low`` is the lowest MP angle and ``mp_over``/``ip_over`` the
    largest overshoot of an MP/IP past its range since the start (rad), so a range stop
    overrun between two checks is caught. ``c_pivots`` are the ``pivots`` with Chipmunk's
    body pointers (read through its C accessors, as Pymunk's properties do);
    ``c_ground_shape`` is the object shape's pointer when there is a ground, else None.
    Returns ``(reason, gap_mm, ground_penetration_mm)``.
    """
    if not all(map(_isfinite, (ox, oy, vx, vy, qM1, qI1, qM2, qI2, *dq))):
        return "NaN or infinite state", 0.0, 0.0
    gap = 0.0
    for parent, anchor, child in c_pivots:
        pp = _cp.cpBodyLocalToWorld(parent, anchor)
        cp = _cp.cpBodyGetPosition(child)
        g = (pp.x - cp.x) ** 2 + (pp.y - cp.y) ** 2
        if g > gap:
            gap = g
    gap = math.sqrt(gap)
    pen = -_cp.cpShapeGetBB(c_ground_shape).b if c_ground_shape is not None else 0.0
    pen = pen if pen > 0.0 else 0.0
    if vx * vx + vy * vy > max_v * max_v:
        return f"object speed {math.hypot(vx, vy) * 1e-3:.3g} m/s above the limit", gap, pen
    if max(map(abs, dq)) > 500.0:
        return "joint speed above 500 rad/s (runaway)", gap, pen
    if mp_low < -stop_tol:
        return f"MP stop violated by {-mp_low:.3g} rad", gap, pen
    if mp_over > stop_tol:
        return f"MP range stop violated by {mp_over:.3g} rad", gap, pen
    if ip_over > stop_tol:
        return f"IP range stop violated by {ip_over:.3g} rad", gap, pen
    if min(qM1 + qI1, qM2 + qI2) - th < -stop_tol:
        f = 1 if qM1 + qI1 <= qM2 + qI2 else 2
        return f"parallel-link stopper {f} violated by {th - min(qM1 + qI1, qM2 + qI2):.3g} rad", gap, pen
    if gap > max_gap:
        for name, (parent, anchor, child) in zip(_PIVOT_NAMES, pivots, strict=True):
            px, py = parent.local_to_world(anchor)
            cx, cy = child.position
            if (px - cx) ** 2 + (py - cy) ** 2 > max_gap * max_gap:
                return f"{name} joint separated by {math.hypot(px - cx, py - cy):.3g} mm", gap, pen
    if pen > max_pen:
        return f"object {pen:.3g} mm into the ground", gap, pen
    return "", gap, pen
