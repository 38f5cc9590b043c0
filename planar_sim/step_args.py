"""What the trial step reads besides the engine's buffers: its state, constants and indices, in its order.

:func:`planar_sim.step.loop_steps` unpacks its state ``s`` in the order of :data:`STATE`, its
float constants ``c`` in the order of :func:`constants`' parameters and its int constants
``ci`` in the order of :func:`int_constants`' (the buffer indices last, in the order of
:data:`INDICES`); the trial loop (:mod:`planar_sim.trial_loop`) builds them with these
functions, and :mod:`planar_sim.jit` builds sample arguments of the compiled kernel's types
with them. ``tests/unit/planar_sim/test_step.py`` checks the orders against ``loop_steps``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

__all__ = ["STATE", "INDICES", "TUPLE_SIZES", "initial_state", "constants", "int_constants", "engine_indices"]

#: The loop's state carried from one call to the next, in order (see the module notes).
STATE = (
    "theta_c",  # crawler travel, m
    "v_belt",  # belt speed, m/s
    "T_s",  # slider-side tension, N
    "T_m",  # motor-side tension, N
    "v_palm",  # palm speed, mm/s
    "y_palm",  # palm height, mm
    "piece",  # piece of the slider law (planar_sim.crawler.SliderLaw)
    "mode",  # slider mode (code into MODES)
    "n_quiet",  # hold steps in a row with every joint settled
    "feedback",  # the palm feedback is on
    "j_draw",  # index of the next disturbance draw
    "k_draw",  # the step it is made at
    "fxd",  # disturbance force per metre of lift, g mm/s^2 per m
    "fyd",
    "tqd",  # disturbance torque per metre of lift, g mm^2/s^2 per m
    "score",  # highest lift of the held object, mm
    "left_ground",  # the object was off the ground in the lift
    "held",  # the object is within hold_margin of its lift-start place (the last lift step)
    "y_lift0",  # palm height at the lift start, mm
    "rel0x",  # object position relative to the palm at the lift start, mm
    "rel0y",
    "obj_y0",  # object height at the lift start, mm
    "loM1",  # extreme joint angles so far, rad
    "hiM1",
    "loM2",
    "hiM2",
    "loI1",
    "hiI1",
    "loI2",
    "hiI2",
)


def initial_state(y_palm: float, feedback: bool, th: float) -> tuple:
    """The loop's state at a trial's start (:data:`STATE`): the palm at ``y_palm`` (mm), the
    feedback on or off, the joint extremes at the open hand (MPs 0, IPs ``th``, rad)."""
    th = float(th)
    return (0.0, 0.0, 0.0, 0.0, 0.0, float(y_palm), 0, 0, 0, bool(feedback), 0, 0, 0.0, 0.0, 0.0, 0.0) + (
        (False, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, th, th, th, th)
    )


#: The lengths of the tuples among :func:`constants`' arguments.
TUPLE_SIZES = {"bu_den": 4, "bu_s": 4, "bu_o": 4, "breaks": 3}


def constants(
    *,
    dt: float,
    T_max: float,
    fixed: float,
    c1: float,
    c2: float,
    ctip: float,
    rho: float,
    s0: float,
    m_b: float,
    mg_b: float,
    bu_c: float,
    bu_r0: float,
    bu_r1: float,
    bu_r2: float,
    tip_target: float,
    ff: float,
    k_fb: float,
    v_fb_max: float,
    settle: float,
    newton: float,
    newton_metre: float,
    mm: float,
    v_lift: float,
    fall2: float,
    hold2: float,
    r_obj: float,
    h_cap: float,
    gF: float,
    gT: float,
    f_sl: float,
    v_eps: float,
    bu_den: tuple[float, ...],
    bu_s: tuple[float, ...],
    bu_o: tuple[float, ...],
    breaks: tuple[float, ...],
) -> tuple:
    """The loop's float constants ``c`` in the order :func:`loop_steps` unpacks them (see trial_loop)."""
    return (
        *(
            float(v)
            for v in (dt, T_max, fixed, c1, c2, ctip, rho, s0, m_b, mg_b, bu_c, bu_r0, bu_r1, bu_r2)
            + (tip_target, ff, k_fb, v_fb_max, settle, newton, newton_metre, mm, v_lift, fall2, hold2)
            + (r_obj, h_cap, gF, gT, f_sl, v_eps)
        ),
        *(tuple(float(v) for v in x) for x in (bu_den, bu_s, bu_o, breaks)),
    )


def int_constants(
    *,
    n_ramp: int,
    n_hold_max: int,
    n_settle: int,
    n_per_draw: int,
    n_lift_max: int,
    has_fixed: bool,
    blocked: bool,
    fric: bool,
    tangential: bool,
    until_contact: bool,
    movable: bool,
    has_ground: bool,
    positions_first: bool,
    index: Mapping[str, int],
) -> tuple[int, ...]:
    """The loop's int constants ``ci`` (counts, flags 0/1, buffer indices) in :func:`loop_steps`' order.

    ``index`` holds the state indices ``i_*`` and load indices ``j_*`` of :data:`INDICES`.
    """
    flags = (has_fixed, blocked, fric, tangential, until_contact, movable, has_ground, positions_first)
    return (
        int(n_ramp),
        int(n_hold_max),
        int(n_settle),
        int(n_per_draw),
        int(n_lift_max),
        *(int(bool(f)) for f in flags),
        *(int(index[n]) for n in INDICES),
    )


#: The buffer indices in ``ci``: ``i_*`` into the state (body, field), ``j_*`` into the load.
INDICES: dict[str, tuple[str, str]] = {
    "i_aP1": ("pp1", "angle"),
    "i_aD1": ("dp1", "angle"),
    "i_aP2": ("pp2", "angle"),
    "i_aD2": ("dp2", "angle"),
    "i_wP1": ("pp1", "w"),
    "i_wD1": ("dp1", "w"),
    "i_wP2": ("pp2", "w"),
    "i_wD2": ("dp2", "w"),
    "i_p2x": ("dp2", "x"),
    "i_p2y": ("dp2", "y"),
    "i_bx": ("belt", "x"),
    "i_by": ("belt", "y"),
    "i_bvx": ("belt", "vx"),
    "i_bvy": ("belt", "vy"),
    "i_dvx": ("dp2", "vx"),
    "i_dvy": ("dp2", "vy"),
    "i_y_dp1": ("dp1", "y"),
    "i_vy_dp1": ("dp1", "vy"),
    "i_vy_dp2": ("dp2", "vy"),
    "i_ox": ("object", "x"),
    "i_oy": ("object", "y"),
    "j_pp1": ("pp1", "torque"),
    "j_dp1": ("dp1", "torque"),
    "j_pp2": ("pp2", "torque"),
    "j_dp2": ("dp2", "torque"),
    "j_bx": ("belt", "fx"),
    "j_by": ("belt", "fy"),
    "j_dx": ("dp2", "fx"),
    "j_dy": ("dp2", "fy"),
    "j_ox": ("object", "fx"),
    "j_oy": ("object", "fy"),
    "j_ot": ("object", "torque"),
}


def engine_indices(state_index: Callable[[str, str], int], load_index: Callable[[str, str], int]) -> dict:
    """:data:`INDICES` resolved by an engine's ``state_index`` and ``load_index``."""
    return {n: (state_index if n[0] == "i" else load_index)(b, f) for n, (b, f) in INDICES.items()}
