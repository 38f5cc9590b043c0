"""The trial's loop step, defined once: run as plain Python, or compiled by numba where it is installed.

:func:`loop_steps` makes the steps of a grasp trial (:mod:`planar_sim.trial_loop`) from one
check to the next: per step the motor tension's ramp, the belt and slider's implicit update,
the joint torques (eq. 1 and the passive torques, from the tendon model's generated step
functions, :func:`tendon_model.scalar.step_model`), the palm feedback or the lift's
disturbance, the joint extremes and the mode switches; then the engine's step, and after it
the tests that need no more than the state (the hold's settle count, the lift's fall, hold
and cap tests). It stops after the step that completes a multiple of ``check_every``, or
after a step whose consequence the trial loop decides (the hold's end, an object near the
ground, whose lowest point only the engine knows, the trial's end).

The same code object runs both ways. In Python, :func:`python_loop` binds it to the engine's
operations (:meth:`planar_sim.engine.Engine.loop_ops`) and the design's model functions as
its globals; :mod:`planar_sim.jit` compiles it with numba, its globals then being numba
functions of the same names that call Chipmunk's C functions directly
(:mod:`planar_sim._chipmunk_ops`) and the model functions compiled from the same generated
source. So the code may use only what numba compiles: floats, ints and bools, tuples,
indexing of the buffers, ``math``'s functions, calls of those globals; and its globals are
only those (plus the status codes below). Numba compiles without fast-math: the same
doubles come out, in the same order, bit for bit (``tests/unit/planar_sim/test_jit.py``).

It is written for the Python loop's speed too (a Python step's cost is its name lookups
and calls): what a step reads is a local (the constants are unpacked from their tuples once per
call, which makes up to ``check_every`` steps), the engine's buffers are indexed directly, and
the engine's operations are Chipmunk's calls with no layer between (``PymunkEngine.loop_ops``).

The arguments, in order (``pymunk`` units: mm, g, s, rad; tensions N, torques N m, the
belt's speed m/s):

``k, k_end``
    The first step to make and the step to stop before at the latest.
``phase, k_phase``
    0 the tension's ramp, 1 the hold, 2 the lift (3 done); the step the phase began.
``s``
    The loop's state, :data:`planar_sim.step_args.STATE` in order.
``st, ld``
    The engine's state and load buffers (:attr:`Engine.state`, :attr:`Engine.load`).
``c, ci``
    The trial's constants: floats and tuples, ints (:func:`planar_sim.step_args.constants`,
    :func:`~planar_sim.step_args.int_constants`).
``eh``
    What the engine's operations need (None in Python; Chipmunk's pointers compiled).
``d_angle, d_sign``
    The lift's disturbance draws (directions, rad; torque signs).
``ev_k, ev_m``
    Room for the mode switches of one call (``check_every`` entries): their steps and modes.
``ta, tp, tx, tf``
    The design's terms of ``actuation``, ``passive``, ``x_t``, ``actuation_friction``
    (:attr:`tendon_model.scalar.StepModel.terms`).

It returns ``(k, phase, k_phase, status, capped, n_events, s, q)``: the first step not made,
the phase then, why it stopped (:data:`RUN`, :data:`HOLD_END`, :data:`BOTTOM`, :data:`FELL`,
:data:`CAP`), whether the lift reached its cap at the last step (for :data:`BOTTOM`), the
number of mode switches in ``ev_k``/``ev_m``, the state and the last step's joint angles,
rates and tendon-end displacement ``(qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, x_t)``,
read before it, which the trial's checks and traces use.
"""

from __future__ import annotations

import types
from collections.abc import Callable, Mapping
from math import cos, sin, tanh
from typing import Any

__all__ = [
    "loop_steps",
    "python_loop",
    "PythonLoop",
    "MODES",
    "RUN",
    "HOLD_END",
    "BOTTOM",
    "FELL",
    "CAP",
]

#: Why :func:`loop_steps` stopped: it made the steps up to ``k_end``.
RUN = 0
#: The hold ends after the last step (settled, or ``hold_max``): the trial loop decides what follows.
HOLD_END = 1
#: In the lift the object is near the ground: the trial loop asks the engine for its lowest point.
BOTTOM = 2
#: The object moved ``fall_margin`` relative to the palm: the trial ended.
FELL = 3
#: The lift reached ``lift_cap`` (or its longest time): the trial ended.
CAP = 4

#: The slider modes by their codes in the loop.
MODES = ("a", "b", "c")


def _unbound(*args: Any) -> Any:
    raise RuntimeError("loop_steps runs bound to a design's model functions and an engine (python_loop, jit)")


# The globals loop_steps calls: the tendon model's step functions and the engine's operations,
# bound per model variant and engine (python_loop; planar_sim.jit for the compiled loop).
actuation = passive = x_t = actuation_friction = _unbound
engine_step = place_belt = set_palm_velocity = touches_hand = tangential_tip = _unbound


def loop_steps(k, k_end, phase, k_phase, s, st, ld, c, ci, eh, d_angle, d_sign, ev_k, ev_m, ta, tp, tx, tf):
    """Make the loop steps from ``k`` on, before ``k_end``; see the module notes for the arguments."""
    (
        dt, T_max, fixed, c1, c2, ctip, rho, s0, m_b, mg_b, bu_c, bu_r0, bu_r1, bu_r2,
        tip_target, ff, k_fb, v_fb_max, settle, newton, newton_metre, mm, v_lift, fall2, hold2,
        r_obj, h_cap, gF, gT, f_sl, v_eps, bu_den, bu_s, bu_o, breaks,
    ) = c  # fmt: skip
    (
        n_ramp, n_hold_max, n_settle, n_per_draw, n_lift_max,
        has_fixed, blocked, fric, tangential, until_contact, movable, has_ground, positions_first,
        i_aP1, i_aD1, i_aP2, i_aD2, i_wP1, i_wD1, i_wP2, i_wD2, i_p2x, i_p2y,
        i_bx, i_by, i_bvx, i_bvy, i_dvx, i_dvy, i_y_dp1, i_vy_dp1, i_vy_dp2, i_ox, i_oy,
        j_pp1, j_dp1, j_pp2, j_dp2, j_bx, j_by, j_dx, j_dy, j_ox, j_oy, j_ot,
    ) = ci  # fmt: skip
    (
        theta_c, v_belt, T_s, T_m, v_palm, y_palm, piece, mode, n_quiet, feedback, j_draw, k_draw,
        fxd, fyd, tqd, score, left_ground, held, y_lift0, rel0x, rel0y, obj_y0,
        loM1, hiM1, loM2, hiM2, loI1, hiI1, loI2, hiI2,
    ) = s  # fmt: skip
    b0, b1, b2 = breaks
    _sin, _cos, _tanh = sin, cos, tanh  # as locals: a plain Python loop reads a local faster
    status = RUN
    capped = False
    n_ev = 0
    qM1 = qI1 = qM2 = qI2 = dqM1 = dqI1 = dqM2 = dqI2 = x0 = 0.0
    while k < k_end:
        aP1 = st[i_aP1]
        aD1 = st[i_aD1]
        aP2 = st[i_aP2]
        aD2 = st[i_aD2]
        wP1 = st[i_wP1]
        wD1 = st[i_wD1]
        wP2 = st[i_wP2]
        wD2 = st[i_wD2]
        p2x = st[i_p2x]
        p2y = st[i_p2y]
        qM1 = c1 - aP1
        qI1 = aP1 - aD1
        qM2 = aP2 - c2
        qI2 = aD2 - aP2
        dqM1 = -wP1
        dqI1 = wP1 - wD1
        dqM2 = wP2
        dqI2 = wD2 - wP2
        # Extreme joint angles over the trial, every step so a transient between checks is not missed.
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
            T_m = fixed if has_fixed else T_max * (k / n_ramp if k < n_ramp else 1.0)

        # Belt: add this step's slide to theta_c and put the belt body back on its place.
        cd = _cos(aD2)
        sd = _sin(aD2)
        if blocked:
            x0 = x_t(qM2, qI2, theta_c, tx)
            xn = x_t(qM2 + dt * dqM2, qI2 + dt * dqI2, theta_c, tx)
            piece = 0 if xn <= b0 else 1 if xn <= b1 else 2 if xn < b2 else 3  # SliderLaw.piece
            T_s = bu_s[piece] * xn + bu_o[piece]  # SliderLaw.tension
        else:
            pbx = st[i_bx]
            pby = st[i_by]
            vbx = st[i_bvx]
            vby = st[i_bvy]
            vdx = st[i_dvx]
            vdy = st[i_dvy]
            nx = p2x + s0 * cd
            ny = p2y + s0 * sd
            theta_c -= ((pbx - nx) * cd + (pby - ny) * sd) * 1e-3
            place_belt(eh, nx, ny)
            # Both centres lie on the DP axis, so the DP's turning adds nothing along it.
            v_belt = -((vbx - vdx) * cd + (vby - vdy) * sd) * 1e-3
            # Pymunk moves positions with the current velocities before it applies this step's
            # forces, so the belt force acts on x_t two position updates ahead; an engine that
            # updates velocities first (MuJoCo), one.
            x0 = x_t(qM2, qI2, theta_c, tx)
            x1 = x_t(qM2 + dt * dqM2, qI2 + dt * dqI2, theta_c, tx)
            w = (x1 - x0) / dt
            if fric:  # belt drive a_m*T_m - a_s*T_s less the slider's smoothed Coulomb force in mode b
                fr = actuation_friction(qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, v_belt, T_m, T_s, tf)
                a_m, a_s = fr[5], fr[6]
                fs = f_sl * _tanh((w + v_belt) / v_eps) if mode == 1 else 0.0
                drive = (T_m * a_m) / a_s - fs
            else:
                fs = 0.0
                drive = T_m
            # planar_sim.crawler.belt_update(law, xt, v_belt, w, drive, m_b, b_c, dt), written out
            # with its per-trial constants (belt_step).
            xt = x1 + dt * v_belt if positions_first else x0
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
                tangential_tip(eh, p2x + ctip * cd, p2y + ctip * sd, cd, sd, v_belt * mm)

        if fric:
            fr = actuation_friction(qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, v_belt, T_m, T_s, tf)
            tM1, tI1, tM2, tI2 = fr[0], fr[1], fr[2], fr[3]
        else:
            tM1, tI1, tM2, tI2, _tc = actuation(qM1, qI1, qM2, qI2, T_m, T_s, ta)
        pM1, pI1, pM2, pI2 = passive(qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, tp)
        QM1 = tM1 + pM1
        QI1 = tI1 + pI1
        QM2 = tM2 + pM2
        QI2 = tI2 + pI2
        ld[j_pp1] = (QI1 - QM1) * newton_metre
        ld[j_dp1] = -QI1 * newton_metre
        ld[j_pp2] = (QM2 - QI2) * newton_metre
        ld[j_dp2] = QI2 * newton_metre

        if piece != 1:  # the mode of each piece: a, a, b, c (piece 1 keeps the mode it has)
            new = 0 if piece < 2 else piece - 1
            if new != mode:
                ev_k[n_ev] = k
                ev_m[n_ev] = new
                n_ev += 1
                mode = new

        if phase < 2:
            if feedback and until_contact and touches_hand(eh):
                # Opt-in: the feedback ends at the first hand-object contact; the palm holds its height.
                feedback = False
                set_palm_velocity(eh, 0.0)
                v_palm = 0.0
            if feedback:
                # Lower tip and its vertical speed relative to the palm (what the joints do to it): the
                # palm cancels that speed and corrects the height error with time constant
                # palm_gain_time, so the tip holds its height instead of sagging onto the ground.
                y1 = st[i_y_dp1] + ctip * _sin(aD1)
                y2 = p2y + ctip * sd
                if y1 <= y2:
                    low = y1 - rho
                    v_rel = st[i_vy_dp1] + wD1 * ctip * _cos(aD1) - v_palm
                else:
                    low = y2 - rho
                    v_rel = st[i_vy_dp2] + wD2 * ctip * cd - v_palm
                v = (tip_target - low) * k_fb - v_rel * ff
                v = 0.0 if v < 0.0 else (v_fb_max if v > v_fb_max else v)
                set_palm_velocity(eh, v)
                v_palm = v
                y_palm += v * dt
        else:
            if k == k_draw:  # a new draw every n_per_draw steps of the lift
                a = d_angle[j_draw]
                fxd = gF * _cos(a) * newton
                fyd = gF * _sin(a) * newton
                tqd = gT * d_sign[j_draw] * newton_metre
                j_draw += 1
                k_draw += n_per_draw
            if movable:
                h_m = (y_palm - y_lift0) * 1e-3
                ld[j_ox] = fxd * h_m
                ld[j_oy] = fyd * h_m
                ld[j_ot] = tqd * h_m
            y_palm += v_lift * dt

        engine_step(eh)
        k += 1

        if phase == 2:
            # Every step, so the trial ends at the step the object leaves the hand: nothing that
            # happens after (a finger snapping shut on nothing) can void a score already earned.
            ox = st[i_ox]
            oy = st[i_oy]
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
            capped = k - k_phase >= n_lift_max or h >= h_cap
            if d2 > fall2:
                phase = 3
                status = FELL
                break
            if oy - r_obj >= 2.0:
                left_ground = True
            elif has_ground:
                status = BOTTOM  # the object's lowest point decides (the engine's bounding box)
                break
            if capped:
                phase = 3
                status = CAP
                break
        elif phase == 1:
            if abs(dqM1) < settle and abs(dqI1) < settle and abs(dqM2) < settle and abs(dqI2) < settle:
                n_quiet += 1
            else:
                n_quiet = 0
            if n_quiet >= n_settle or k - k_phase >= n_hold_max:
                status = HOLD_END
                break
        elif phase == 0 and k >= n_ramp:
            phase = 1
            k_phase = k
            T_m = fixed if has_fixed else T_max

    s = (
        theta_c, v_belt, T_s, T_m, v_palm, y_palm, piece, mode, n_quiet, feedback, j_draw, k_draw,
        fxd, fyd, tqd, score, left_ground, held, y_lift0, rel0x, rel0y, obj_y0,
        loM1, hiM1, loM2, hiM2, loI1, hiI1, loI2, hiI2,
    )  # fmt: skip
    return k, phase, k_phase, status, capped, n_ev, s, (qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, x0)


#: What :func:`loop_steps` calls besides ``math``: the engine's operations (``eh`` first) ...
ENGINE_OPS = ("engine_step", "place_belt", "set_palm_velocity", "touches_hand", "tangential_tip")
#: ... and the tendon model's step functions (their terms last).
MODEL_FUNCTIONS = ("actuation", "passive", "x_t", "actuation_friction")


def python_loop(functions: Mapping[str, Callable[..., Any]], ops: Mapping[str, Callable[..., Any]]) -> Any:
    """:func:`loop_steps` as plain Python with a design's model functions and an engine's operations.

    Parameters
    ----------
    functions : mapping
        :data:`MODEL_FUNCTIONS` by name (:attr:`tendon_model.scalar.StepModel.functions`).
    ops : mapping
        :data:`ENGINE_OPS` by name (:meth:`planar_sim.engine.Engine.loop_ops`).

    Returns
    -------
    callable
        The same code as :func:`loop_steps`, with these as its globals.
    """
    scope = dict(globals())
    scope.update({n: functions[n] for n in MODEL_FUNCTIONS})
    scope.update({n: ops[n] for n in ENGINE_OPS})
    code = loop_steps.__code__
    return types.FunctionType(code, scope, "loop_steps", loop_steps.__defaults__)


class PythonLoop:
    """:func:`loop_steps` in plain Python for one trial: its engine's buffers and operations bound.

    Parameters
    ----------
    model : StepModel
        The design's step functions (:func:`tendon_model.scalar.step_model`).
    eng : Engine
        The trial's engine (its :attr:`~planar_sim.engine.Engine.state`, ``load`` and
        :meth:`~planar_sim.engine.Engine.loop_ops`).
    n_events : int
        Room for the mode switches of one call: the most steps a call makes (``check_every``).

    Attributes
    ----------
    run : callable
        ``run(k, k_end, phase, k_phase, s, c, ci, draws, terms)``: :func:`loop_steps` with the
        trial's buffers; ``draws`` from :meth:`draws`, ``terms`` the model's terms in
        :data:`MODEL_FUNCTIONS` order.
    ev_k, ev_m : list of int
        The mode switches of the last call (see :func:`loop_steps`).
    compiled : bool
        False.
    """

    compiled = False

    def __init__(self, model: Any, eng: Any, n_events: int) -> None:
        fn = python_loop(model.functions, eng.loop_ops())
        st, ld = eng.state, eng.load
        ev_k = self.ev_k = [0] * n_events
        ev_m = self.ev_m = [0] * n_events

        def run(k: int, k_end: int, phase: int, k_phase: int, s: tuple, *fixed: tuple) -> tuple:
            c, ci, draws, terms = fixed
            d_angle, d_sign = draws
            return fn(k, k_end, phase, k_phase, s, st, ld, c, ci, None, d_angle, d_sign, ev_k, ev_m, *terms)

        self.run = run

    @staticmethod
    def draws(d_angle: list[float], d_sign: list[float]) -> tuple:
        """The lift's draws as :func:`loop_steps` reads them here (Python lists)."""
        return d_angle, d_sign
