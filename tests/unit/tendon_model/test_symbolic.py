"""Symbolic identities of the derivation (layer 1 of the test pyramid)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from tendon_model import slider
from tendon_model import symbolic as sym


def test_direct_run_identities_hold():
    checks = sym.verify_direct_run()
    assert checks == {k: True for k in checks}
    assert set(checks) == {"chord", "chord_sign", "arm_squared", "arm_sign", "arm_extension"}


def test_direct_run_arm_equals_paper_formula_on_its_domain():
    R = sp.Symbol("R", positive=True)
    th = sp.Symbol("theta", real=True)
    arm = sym.direct_run_moment_arm(R, th)
    f = sp.lambdify(th, arm / R - sp.sqrt(1 + sp.sin(th)), "numpy")
    grid = np.linspace(-np.pi / 2 + 1e-6, 3 * np.pi / 2 - 1e-6, 2001)
    # Near the domain ends 1 + sin(theta) ~ 5e-13, and its rounding error (~1e-16)
    # passes through sqrt with gain 1/(2 sqrt(5e-13)) ~ 7e5: ~1e-10 is the conditioning.
    assert np.max(np.abs(f(grid))) < 1e-10
    assert np.max(np.abs(f(grid[100:-100]))) < 1e-14
    # Beyond the domain the derived arm turns negative while the printed one cannot:
    assert float(arm.subs({R: 1, th: 3 * sp.pi / 2 + sp.Rational(1, 10)})) < 0


def test_chord_matches_point_distance_before_the_points_meet():
    R = sp.Symbol("R", positive=True)
    th = sp.Symbol("theta", real=True)
    A, B = sym.direct_run_points(R, th)
    dist = sp.lambdify(th, sp.sqrt((A - B).dot(A - B)).subs(R, 1), "numpy")
    L = sp.lambdify(th, sym.direct_run_length(1, th), "numpy")
    grid = np.linspace(-np.pi / 2, np.pi / 2, 101)
    np.testing.assert_allclose(L(grid), dist(grid), atol=1e-14)
    beyond = np.linspace(np.pi / 2 + 0.1, 2 * np.pi / 3, 5)
    np.testing.assert_allclose(L(beyond), -dist(beyond), atol=1e-14)  # the signed continuation


def test_pulley_runs():
    r, th = sp.symbols("r theta", positive=True)
    assert -sp.diff(sym.pulley_run_length(r, th, flexing=True), th) == r
    assert -sp.diff(sym.pulley_run_length(r, th, flexing=False), th) == -r


def test_virtual_work_equals_printed_eq1():
    checks = sym.verify_actuation()
    assert checks == {"eq1": True, "T_s_column": True, "x_ofs": True}


def test_x_offset_and_slider_run():
    P = sym.P
    assert sp.simplify(sym.x_offset() + P["r_I"] * P["theta_ofs"]) == 0
    expect = sym.Q[4] + P["r_I"] * sym.Q[3] - P["r_M"] * sym.Q[2] - P["r_I"] * P["theta_ofs"]
    assert sp.simplify(sym.slider_run_displacement() - expect) == 0


def test_actuation_has_T_s_column_minus_grad_x_t():
    tau = sym.actuation_from_tensions_exprs()
    x_t = sym.slider_run_displacement()
    for i, v in enumerate(sym.Q):
        assert sp.simplify(tau[i].diff(sym.T_S) + x_t.diff(v)) == 0


def test_flat_T_s_equals_nested_max_form():
    x, K, ks, Tpt, xm = sp.symbols("x_t K k_s T_pt x_max", real=True)
    e = slider.slider_expressions(x, K, ks, Tpt, xm)
    f = sp.lambdify((x, K, ks, Tpt, xm), [e.x_s, e.T_s], "numpy")
    rng = np.random.default_rng(0)
    for _ in range(20):
        Kv, ksv, Tv, xmv = (
            10 ** rng.uniform(3, 6),
            rng.uniform(20, 5000),
            rng.uniform(0, 50),
            rng.uniform(0.005, 0.03),
        )
        xt = np.linspace(-0.01, 0.06, 701)
        xs, Ts = f(xt, Kv, ksv, Tv, xmv)
        xs_ref = np.clip((Kv * xt - Tv) / (Kv + ksv), 0, xmv)
        np.testing.assert_allclose(xs, xs_ref, rtol=1e-13, atol=1e-16)
        np.testing.assert_allclose(Ts, np.maximum(Kv * (xt - xs_ref), 0), rtol=1e-12, atol=1e-10)


def test_slider_mode_labels_follow_the_piecewise_boundaries():
    m = slider.slider_mode(np.array([-1e-3, 0.0, 1e-9, 0.01, 0.02, 0.03]), 0.02)
    assert m.tolist() == ["a", "a", "b", "b", "c", "c"]


@pytest.mark.parametrize("literal_stopper", [False, True])
def test_stopper_sign(literal_stopper):
    v = sym.Variant(False, literal_stopper)
    qM, qI = sp.symbols("qM qI", real=True)
    tp = sym.stopper_coupling_expr(qM, qI, v)
    past = {qM: 0, qI: sym.P["theta_ofs"] - sp.Rational(1, 10)}
    val = tp.subs(past)
    # Physical reading: +K'*0.1 (pushes back to parallel); literal: -K'*0.1 (pushes further).
    expect = (-1 if literal_stopper else 1) * sym.P["K_stop"] / 10
    assert sp.simplify(val - expect) == 0


def test_passive_torque_is_gradient_of_spring_potential_in_spring_branch():
    # Energy is never created by the springs: without damping and stopper the
    # torques are minus the gradient of V = k_e/2 (dev + th_e)^2 + k_e/2 (qM + th_e)^2 per finger.
    P = sym.P
    tau = sym.passive_torque_exprs(sym.DEFAULT_VARIANT, stopper=False)
    V = 0
    for qM, qI in ((sym.Q[0], sym.Q[1]), (sym.Q[2], sym.Q[3])):
        dev = qI - (P["theta_ofs"] - qM)
        V += P["k_e"] / 2 * (dev + P["theta_e_ofs"]) ** 2 + P["k_e"] / 2 * (qM + P["theta_e_ofs"]) ** 2
    damp = {s: 0 for s in sym.DQ}
    for i, v in enumerate(sym.Q[:4]):
        assert sp.simplify(tau[i].subs(damp) + V.diff(v)) == 0


def test_design_derivatives_cover_every_parameter():
    d = sym.design_derivative_exprs(sym.DEFAULT_VARIANT)
    assert tuple(d) == sym.PARAM_NAMES
    # lengths do not enter the torques
    for n in ("l_D", "l_P", "l_M", "link_thickness", "tip_radius", "T_max"):
        assert all(e == 0 for e in d[n])
    # d tau~_M1 / d R_M includes r_M = R_M - delta: T_m*(sqrt(2) sin(q/2 + pi/4) + 1)
    q = sym.Q[0]
    assert (
        sp.simplify(sp.expand_trig(d["R_M"][0] - sym.T_M * (sp.sqrt(2) * sp.sin(q / 2 + sp.pi / 4) + 1))) == 0
    )
