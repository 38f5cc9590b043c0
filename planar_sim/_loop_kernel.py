"""The trial loop's step, compiled with numba (imported by planar_sim.jit only).

:func:`loop_steps` is the loop step (ramp, hold and lift) of ``planar_sim.trial._simulate`` for its default
configuration, written again line for line so that numba can compile it: the same doubles in
the same order (numba compiles without fast-math, so nothing is reassociated or fused), the
same Chipmunk calls. Chipmunk is called through ctypes prototypes on the addresses of its
functions in Pymunk's cffi library: pointers are passed as 64-bit integers and a ``cpVect``
argument as two doubles, which is the same register use on x86-64 System V and on AArch64
(:func:`planar_sim.jit.available` refuses other platforms). The tendon model's three step
functions are written again too, with their design-only terms passed in;
:func:`planar_sim.jit.model_matches` compares them with the generated ones before a design
uses them.
"""

from __future__ import annotations

import ctypes
import math

import numba
from pymunk._chipmunk_cffi import ffi, lib

_U64, _D = ctypes.c_uint64, ctypes.c_double


def _c_function(name: str, *args: type) -> ctypes._CFuncPtr:
    address = int(ffi.cast("uintptr_t", ffi.addressof(lib, name)))
    return ctypes.CFUNCTYPE(None, *args)(address)


_space_step = _c_function("cpSpaceStep", _U64, _D)
_each_body = _c_function("cpSpaceEachBody", _U64, _U64, _U64)
_set_position = _c_function("cpBodySetPosition", _U64, _D, _D)
_set_velocity = _c_function("cpBodySetVelocity", _U64, _D, _D)


@numba.njit(cache=True)
def actuation(qM1, qI1, qM2, qI2, T_m, T_s, c):
    """Eq. 1 as the generated ``actuation`` template computes it (``c``: see jit.model_constants)."""
    x0, x2, x3, x4, k5, r_I = c[0], c[1], c[2], c[3], c[4], c[5]
    return (
        T_m * (x2 * math.sin(0.5 * qM1 + x0) + x3),
        T_m * (k5 + x4 * math.sin(0.5 * qI1 + x0)),
        T_m * x2 * math.sin(0.5 * qM2 + x0) + T_s * x3,
        T_m * x4 * math.sin(0.5 * qI2 + x0) - T_s * r_I,
    )


@numba.njit(cache=True)
def passive(qM1, qI1, qM2, qI2, dM1, dI1, dM2, dI2, c):
    """The passive joint torques as the generated ``passive`` template computes them."""
    theta_e_ofs, x1, k_e, kd = c[0], c[1], c[2], c[3]
    x0 = qM1 + theta_e_ofs
    x2 = k_e * (qI1 + x0 + x1)
    x3 = qM2 + theta_e_ofs
    x4 = k_e * (qI2 + x1 + x3)
    return (kd * dM1 - k_e * x0 - x2, kd * dI1 - x2, kd * dM2 - k_e * x3 - x4, kd * dI2 - x4)


@numba.njit(cache=True)
def x_t(qM2, qI2, theta_c, c):
    """The tendon-end displacement (eq. 2) as the generated ``x_t`` template computes it."""
    return c[0] * qI2 - c[1] + qM2 * c[2] + theta_c


@numba.njit  # not cached: numba does not cache a function that holds ctypes function pointers
def loop_steps(
    st,
    ld,
    g_num,
    s_num,
    ptr,
    idx,
    c,
    act_c,
    pas_c,
    xt_c,
    bu,
    phase,
    k_phase,
    k0,
    k1,
    fv,
    iv,
    ext,
    ev_k,
    ev_m,
    lc,
    draws,
    lv,
    qout,
):
    """Loop steps ``k0 .. k1-1`` of one phase (from step ``k_phase``): 0 the ramp, 1 the hold, 2 the lift.

    The kernel stops before a step whose end the Python loop decides: in the hold the step
    that ends it (the settle count or ``hold_max``, known from the joint rates at the start
    of the step), in the lift the step that reaches the lift's cap (known from the palm's
    height). In the lift it stops after a step whose object test needs the Python loop (the
    object beyond ``fall_margin``, or near the ground, where the loop asks Chipmunk for its
    bounding box): it leaves that step's tests undone, puts the step's joint angles, rates
    and ``x_t`` in ``qout`` and sets ``iv[5]`` to 1. ``iv[4]`` is the first step not made
    (the one after the handed-over step when ``iv[5]`` is 1).

    ``st``/``ld`` are the trial's BodyBatch state and load buffers, ``g_num``/``s_num`` the
    counts of its read and write arrays, ``ptr`` Chipmunk pointers (space, read function and
    data, write function and data, belt body, palm body), ``idx`` buffer indices, ``c`` the
    loop's constants and ``bu`` the belt update's (see :func:`planar_sim.jit.LoopKernel`).
    ``fv`` = (theta_c, v_belt, T_s, v_palm, y_palm, T_m), ``iv`` = (piece, mode, n_events,
    n_quiet, first step not made, handed over, j_draw, k_draw), ``ext``
    = the joint extremes (loM1, hiM1, loM2, hiM2, loI1, hiI1, loI2, hiI2). A mode switch at
    step k to mode m (0 a, 1 b, 2 c) is appended to ``ev_k``/``ev_m`` for the caller's records.
    The lift's constants are ``lc`` (v_lift, fall2, hold2, r_obj, has_ground, movable, gF, gT,
    n_per_draw, n_lift_max, h_cap, y_lift0, rel0x, rel0y, obj_y0; Pymunk units), its
    disturbance draws ``draws`` (angles, signs) and its state ``lv`` (fxd, fyd, tqd, score,
    left_ground).
    """
    c_space, g_fn, g_data, s_fn, s_data, c_belt, c_palm = (
        ptr[0],
        ptr[1],
        ptr[2],
        ptr[3],
        ptr[4],
        ptr[5],
        ptr[6],
    )
    dt, h_sub, T_max, c1, c2, s0, m_b, bu_c = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    mg_b, ctip, rho, tip_target, k_fb, ff, v_fb_max = c[8], c[9], c[10], c[11], c[12], c[13], c[14]
    newton, newton_metre, n_ramp, settle, n_settle, n_hold_max = c[15], c[16], c[17], c[18], c[19], c[20]
    theta_c, v_belt, T_s, v_palm, y_palm, T_m = fv[0], fv[1], fv[2], fv[3], fv[4], fv[5]
    piece, mode, n_ev, n_quiet, j_draw, k_draw = iv[0], iv[1], iv[2], iv[3], iv[6], iv[7]
    v_lift, fall2, hold2, r_obj, has_ground, movable, gF, gT = (
        lc[0],
        lc[1],
        lc[2],
        lc[3],
        lc[4],
        lc[5],
        lc[6],
        lc[7],
    )
    n_per_draw, n_lift_max, h_cap, y_lift0, rel0x, rel0y, obj_y0 = (
        lc[8],
        lc[9],
        lc[10],
        lc[11],
        lc[12],
        lc[13],
        lc[14],
    )
    fxd, fyd, tqd, score, left_ground = lv[0], lv[1], lv[2], lv[3], lv[4]
    handed = 0
    loM1, hiM1, loM2, hiM2, loI1, hiI1, loI2, hiI2 = (
        ext[0],
        ext[1],
        ext[2],
        ext[3],
        ext[4],
        ext[5],
        ext[6],
        ext[7],
    )
    k = k0
    while k < k1:
        aP1, aD1, aP2, aD2 = st[idx[0]], st[idx[1]], st[idx[2]], st[idx[3]]
        wP1, wD1, wP2, wD2 = st[idx[4]], st[idx[5]], st[idx[6]], st[idx[7]]
        p2x, p2y = st[idx[8]], st[idx[9]]
        qM1 = c1 - aP1
        qI1 = aP1 - aD1
        qM2 = aP2 - c2
        qI2 = aD2 - aP2
        dqM1 = -wP1
        dqI1 = wP1 - wD1
        dqM2 = wP2
        dqI2 = wD2 - wP2
        if phase == 2:
            if k + 1 - k_phase >= n_lift_max or (y_palm + v_lift * dt) - y_lift0 >= h_cap:
                break  # this step reaches the lift's cap: the Python loop makes it
        if phase == 1:
            quiet = abs(dqM1) < settle and abs(dqI1) < settle and abs(dqM2) < settle and abs(dqI2) < settle
            nq = n_quiet + 1 if quiet else 0
            if nq >= n_settle or k + 1 - k_phase >= n_hold_max:
                break  # this step ends the hold: the Python loop makes it
            n_quiet = nq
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
            T_m = T_max * (k / n_ramp if k < n_ramp else 1.0)
        cd = math.cos(aD2)
        sd = math.sin(aD2)
        pbx, pby, vbx, vby = st[idx[10]], st[idx[11]], st[idx[12]], st[idx[13]]
        vdx, vdy = st[idx[14]], st[idx[15]]
        nx = p2x + s0 * cd
        ny = p2y + s0 * sd
        theta_c -= ((pbx - nx) * cd + (pby - ny) * sd) * 1e-3
        _set_position(c_belt, nx, ny)
        v_belt = -((vbx - vdx) * cd + (vby - vdy) * sd) * 1e-3
        x0 = x_t(qM2, qI2, theta_c, xt_c)
        x1 = x_t(qM2 + dt * dqM2, qI2 + dt * dqI2, theta_c, xt_c)
        w = (x1 - x0) / dt
        xt = x1 + dt * v_belt
        rhs = T_m + m_b * v_belt / dt + bu_c * (xt / dt + w)
        piece = 0 if rhs <= bu[0] else 1 if rhs <= bu[1] else 2 if rhs < bu[2] else 3
        x_new = (rhs - bu[7 + piece]) / bu[3 + piece]
        v_new = (x_new - xt) / dt - w
        T_s = bu[11 + piece] * x_new + bu[7 + piece]
        F = (m_b * (v_new - v_belt) / dt - mg_b * sd) * newton
        fx = -F * cd
        fy = -F * sd
        ld[idx[16]] = fx
        ld[idx[17]] = fy
        ld[idx[18]] = -fx
        ld[idx[19]] = -fy
        tM1, tI1, tM2, tI2 = actuation(qM1, qI1, qM2, qI2, T_m, T_s, act_c)
        pM1, pI1, pM2, pI2 = passive(qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, pas_c)
        QM1 = tM1 + pM1
        QI1 = tI1 + pI1
        QM2 = tM2 + pM2
        QI2 = tI2 + pI2
        ld[idx[20]] = (QI1 - QM1) * newton_metre
        ld[idx[21]] = -QI1 * newton_metre
        ld[idx[22]] = (QM2 - QI2) * newton_metre
        ld[idx[23]] = QI2 * newton_metre
        new = 0 if piece < 2 else piece - 1  # the mode of each piece: a, a, b, c
        if piece != 1 and new != mode:
            ev_k[n_ev] = k
            ev_m[n_ev] = new
            n_ev += 1
            mode = new
        if phase < 2:
            y1 = st[idx[24]] + ctip * math.sin(aD1)
            y2 = p2y + ctip * sd
            if y1 <= y2:
                low = y1 - rho
                v_rel = st[idx[25]] + wD1 * ctip * math.cos(aD1) - v_palm
            else:
                low = y2 - rho
                v_rel = st[idx[26]] + wD2 * ctip * cd - v_palm
            v = (tip_target - low) * k_fb - v_rel * ff
            v = 0.0 if v < 0.0 else (v_fb_max if v > v_fb_max else v)
            _set_velocity(c_palm, 0.0, v)
            v_palm = v
            y_palm += v * dt
        else:
            if k == k_draw:  # a new draw every n_per_draw steps of the lift
                a = draws[0, j_draw]
                fxd = gF * math.cos(a) * newton
                fyd = gF * math.sin(a) * newton
                tqd = gT * draws[1, j_draw] * newton_metre
                j_draw += 1
                k_draw += n_per_draw
            if movable:
                h_m = (y_palm - y_lift0) * 1e-3
                ld[idx[27]] = fxd * h_m
                ld[idx[28]] = fyd * h_m
                ld[idx[29]] = tqd * h_m
            y_palm += v_lift * dt
        s_num[0] = 0
        _each_body(c_space, s_fn, s_data)
        _space_step(c_space, h_sub)
        s_num[0] = 0
        _each_body(c_space, s_fn, s_data)
        _space_step(c_space, h_sub)
        g_num[0] = 0
        _each_body(c_space, g_fn, g_data)
        k += 1
        if phase == 2:
            ox = st[idx[30]]
            oy = st[idx[31]]
            dxr = ox - rel0x
            dyr = (oy - y_palm) - rel0y
            d2 = dxr * dxr + dyr * dyr
            if d2 > fall2 or (oy - r_obj < 2.0 and has_ground):
                # the Python loop tests this step's object (it may end the trial)
                qout[0], qout[1], qout[2], qout[3] = qM1, qI1, qM2, qI2
                qout[4], qout[5], qout[6], qout[7], qout[8] = dqM1, dqI1, dqM2, dqI2, x0
                handed = 1
                break
            h = y_palm - y_lift0
            if d2 <= hold2:
                lifted = oy - obj_y0
                cand = lifted if lifted < h else h
                if cand > score:
                    score = cand
            if oy - r_obj >= 2.0:
                left_ground = 1.0
    fv[0], fv[1], fv[2], fv[3], fv[4], fv[5] = theta_c, v_belt, T_s, v_palm, y_palm, T_m
    iv[0], iv[1], iv[2], iv[3], iv[4], iv[5], iv[6], iv[7] = (
        piece,
        mode,
        n_ev,
        n_quiet,
        k,
        handed,
        j_draw,
        k_draw,
    )
    lv[0], lv[1], lv[2], lv[3], lv[4] = fxd, fyd, tqd, score, left_ground
    ext[0], ext[1], ext[2], ext[3], ext[4], ext[5], ext[6], ext[7] = (
        loM1,
        hiM1,
        loM2,
        hiM2,
        loI1,
        hiI1,
        loI2,
        hiI2,
    )
