"""The symbolic derivation of the hand's transmission, springs and slider (sympy).

This module is the one source of the model's equations. It derives, rather
than types in, the paper's transmission (Ko 2020, eq. 1):

1. A *direct* tendon run crosses a joint between two routing points at
   distance ``sqrt(2)*R`` from the joint centre, 90 degrees apart at full
   extension, on the flexion side. Flexing the joint by ``theta`` brings them
   to an angular separation ``pi/2 - theta``. The run's length is the chord
   between the points; its moment arm is ``-dL/dtheta``, which equals
   ``R*sqrt(1 + sin(theta))`` (:func:`verify_direct_run` proves it).
2. A *pulley* run wraps a pulley of radius ``r``: its length changes by
   ``-r*theta`` when the joint flexes towards it and ``+r*theta`` otherwise.
3. The motor-side run ``L_m(q)`` (motor -> finger 1 -> palm -> finger 2 ->
   crawler) and the slider-side run ``x_t(q)`` (crawler -> finger 2 -> slider)
   are sums of such pieces. Virtual work gives the generalized forces
   ``tau = -(dL_m/dq)^T T_m - (dx_t/dq)^T T_s``, which
   :func:`verify_actuation` shows equal to the paper's printed eq. 1.

The slider (eq. 2-6) lives in :mod:`tendon_model.slider`; springs, stopper and
damping (eq. 7-10) are :func:`passive_torque_exprs`.

State ``q = (theta_M1, theta_I1, theta_M2, theta_I2, theta_c)`` in rad, rad,
rad, rad, m; joint rates ``dq = (dtheta_M1, dtheta_I1, dtheta_M2, dtheta_I2)``
in rad/s. Design parameters are the symbols :data:`PARAMS`, named after the
numeric fields of :class:`~tendon_model.design.GripperDesign` in
:data:`PARAM_NAMES` order; ``r_M`` is ``R_M - delta``, never its own symbol.

A model *variant* is the pair of design flags ``(literal_mp_spring,
literal_stopper)``: the readings of eq. 7-10 as printed in the paper, which
this project corrects by default (see ``docs/model.md``).
"""

from __future__ import annotations

from dataclasses import fields
from functools import lru_cache
from typing import NamedTuple

import sympy as sp

from .design import GripperDesign
from .scalar import V_EPS, W_EPS
from .slider import SliderExpressions, slider_expressions

__all__ = [
    "Variant",
    "DEFAULT_VARIANT",
    "Q",
    "DQ",
    "T_M",
    "T_S",
    "PARAM_NAMES",
    "PARAMS",
    "P",
    "direct_run_points",
    "direct_run_length",
    "direct_run_moment_arm",
    "pulley_run_length",
    "motor_run_length",
    "slider_run_displacement",
    "x_offset",
    "actuation_from_tensions_exprs",
    "actuation_paper_exprs",
    "slider_exprs",
    "actuation_exprs",
    "stopper_coupling_expr",
    "passive_torque_exprs",
    "joint_torque_exprs",
    "design_derivative_exprs",
    "verify_direct_run",
    "verify_actuation",
    "verify_wraps",
    "RunPiece",
    "tendon_path",
    "direct_run_wrap",
    "pulley_run_wrap",
    "SIGMA",
    "DTHETA_C",
    "V_EPS",
    "W_EPS",
    "tension_profile",
    "actuation_friction_exprs",
    "sliding_velocities",
    "actuation_friction_dynamic_exprs",
    "joint_friction_exprs",
    "single_capstan",
]


class Variant(NamedTuple):
    """Which reading of eq. 7-10 to use (both False: this project's corrected reading).

    Attributes
    ----------
    literal_mp_spring : bool
        MP spring ``-k_e*(theta_M + theta_ofs)`` as printed, instead of
        ``-k_e*(theta_M + theta_e_ofs)``.
    literal_stopper : bool
        Stopper branch ``+K'*(theta_I - theta~_I)`` as printed (it pushes the
        joint further past the stop), instead of ``-K'*(theta_I - theta~_I)``.
    """

    literal_mp_spring: bool = False
    literal_stopper: bool = False


DEFAULT_VARIANT = Variant(False, False)

theta_M1, theta_I1, theta_M2, theta_I2 = sp.symbols("theta_M1 theta_I1 theta_M2 theta_I2", real=True)
theta_c = sp.Symbol("theta_c", real=True)
#: The hand state, rad/rad/rad/rad/m.
Q: tuple[sp.Symbol, ...] = (theta_M1, theta_I1, theta_M2, theta_I2, theta_c)
#: Joint rates, rad/s.
DQ: tuple[sp.Symbol, ...] = sp.symbols("dtheta_M1 dtheta_I1 dtheta_M2 dtheta_I2", real=True)
#: Motor-side and slider-side tendon tensions, N.
T_M = sp.Symbol("T_m", real=True)
T_S = sp.Symbol("T_s", real=True)

#: The numeric design fields that enter the model, in the order of compiled arguments.
PARAM_NAMES: tuple[str, ...] = tuple(
    f.name for f in fields(GripperDesign) if f.name not in ("literal_mp_spring", "literal_stopper")
)
#: One positive real symbol per entry of :data:`PARAM_NAMES`.
PARAMS: tuple[sp.Symbol, ...] = tuple(sp.Symbol(n, positive=True) for n in PARAM_NAMES)
#: The parameter symbols by name; ``P["r_M"]`` is the expression ``R_M - delta``.
P: dict[str, sp.Expr] = dict(zip(PARAM_NAMES, PARAMS, strict=True))
P["r_M"] = P["R_M"] - P["delta"]


# one joint


def direct_run_points(R: sp.Expr, theta: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """Routing points of a direct run in the joint's frame.

    Parameters
    ----------
    R : sympy.Expr
        Moment arm at full extension, m; the points sit at ``sqrt(2)*R``.
    theta : sympy.Expr
        Joint flexion, rad.

    Returns
    -------
    (A, B) : tuple of sympy.Matrix, shape (2, 1)
        ``A`` on the proximal link at +45 degrees; ``B`` on the distal link,
        at -45 degrees at extension and rotated by ``theta`` with it, so the
        angular separation is ``pi/2 - theta``. m.
    """
    rho = sp.sqrt(2) * R
    A = sp.Matrix([rho * sp.cos(sp.pi / 4), rho * sp.sin(sp.pi / 4)])
    B = sp.Matrix([rho * sp.cos(theta - sp.pi / 4), rho * sp.sin(theta - sp.pi / 4)])
    return A, B


def direct_run_length(R: sp.Expr, theta: sp.Expr) -> sp.Expr:
    """Signed chord length of a direct run, ``2*R*(cos(theta/2) - sin(theta/2))``, m.

    Equal to ``|A - B|`` of :func:`direct_run_points` for ``theta <= pi/2``
    (``2*sqrt(2)*R*sin(pi/4 - theta/2)``). Beyond ``pi/2`` the real chord would
    fold back through zero; the signed expression continues it analytically so
    that its moment arm stays ``R*sqrt(1 + sin(theta))`` for
    ``-pi/2 < theta < 3*pi/2``, which the paper's formula assumes (the IP starts
    at ``theta_ofs = 2*pi/3``). See ``docs/model.md``.
    """
    return 2 * R * (sp.cos(theta / 2) - sp.sin(theta / 2))


def direct_run_moment_arm(R: sp.Expr, theta: sp.Expr) -> sp.Expr:
    """Moment arm ``-dL/dtheta`` of a direct run, m (derived by differentiation)."""
    t = sp.Dummy("t", real=True)
    return sp.simplify(-sp.diff(direct_run_length(R, t), t)).subs(t, theta)


def pulley_run_length(r: sp.Expr, theta: sp.Expr, flexing: bool) -> sp.Expr:
    """Length change of a run wrapped on a pulley of radius ``r``, m (up to a constant).

    ``flexing=True`` when the pulley sits on the flexion side, so flexion
    shortens the run (moment arm ``+r``); ``False`` for a pulley that the
    run leaves as the joint flexes (moment arm ``-r``).
    """
    return -r * theta if flexing else r * theta


# the two tendon runs


def motor_run_length(q: tuple[sp.Expr, ...] = Q) -> sp.Expr:
    """Length of the motor-side tendon run ``L_m(q)``, m (up to a constant).

    Finger 1 (no crawler): the MP is crossed by a direct run and by a pulley
    run, both on the flexion side; the IP by a direct run (flexing) and a
    pulley run on the extension side. Finger 2, outgoing pass: direct runs at
    its MP and IP. Then the tendon becomes the crawler: a belt displacement
    ``theta_c`` towards the palm pays tendon out of the motor side, ``-theta_c``.
    The sum of the ``"motor"`` pieces of :func:`tendon_path`, minus ``theta_c``.
    """
    return sum((pc.length for pc in tendon_path(q) if pc.side == "motor"), sp.S.Zero) - q[4]


def x_offset() -> sp.Expr:
    """``x_ofs`` making ``x_t = 0`` in the initial pose (theta_M = 0, theta_I = theta_ofs, theta_c = 0), m.

    Equals ``-r_I*theta_ofs``.
    """
    x0 = _x_t_without_offset((0, P["theta_ofs"], 0, P["theta_ofs"], 0))
    return sp.simplify(-x0)


def _x_t_without_offset(q: tuple[sp.Expr, ...]) -> sp.Expr:
    # Return pass on finger 2: the run comes back from the crawler over the IP
    # pulley (extension side: it pays out as the IP flexes) and the MP pulley
    # (flexion side: it takes in as the MP flexes), then ends at the slider.
    return q[4] + sum((pc.length for pc in tendon_path(q) if pc.side == "slider"), sp.S.Zero)


def slider_run_displacement(q: tuple[sp.Expr, ...] = Q) -> sp.Expr:
    """Tendon-end displacement at the slider ``x_t(q) = theta_c + r_I*theta_I2 - r_M*theta_M2 + x_ofs``, m."""
    return _x_t_without_offset(q) + x_offset()


def actuation_from_tensions_exprs(q: tuple[sp.Expr, ...] = Q) -> sp.Matrix:
    """Eq. 1 by virtual work: ``tau = -(dL_m/dq)^T T_m - (dx_t/dq)^T T_s``, shape (5, 1).

    Entries: (tau~_M1, tau~_I1, tau~_M2, tau~_I2) in N m and tau_c in N, as
    functions of ``q``, ``T_M`` and ``T_S``.
    """
    tau = _virtual_work_actuation()
    return tau.subs(dict(zip(Q, q, strict=True)), simultaneous=True) if tuple(q) != Q else tau


@lru_cache(maxsize=1)
def _virtual_work_actuation() -> sp.ImmutableMatrix:
    L = motor_run_length(Q)
    x_t = slider_run_displacement(Q)
    tau = sp.Matrix([-sp.diff(L, v) * T_M - sp.diff(x_t, v) * T_S for v in Q])
    return sp.ImmutableMatrix(tau.applyfunc(sp.simplify))


def actuation_paper_exprs(q: tuple[sp.Expr, ...] = Q) -> sp.Matrix:
    """Eq. 1 exactly as printed in the paper, shape (5, 1); for checking only."""
    qM1, qI1, qM2, qI2, _ = q
    R_M, R_I, r_I, r_M = P["R_M"], P["R_I"], P["r_I"], P["r_M"]
    a = lambda R, th: R * sp.sqrt(1 + sp.sin(th))  # noqa: E731
    return sp.Matrix(
        [
            (a(R_M, qM1) + r_M) * T_M,
            (a(R_I, qI1) - r_I) * T_M,
            a(R_M, qM2) * T_M + r_M * T_S,
            a(R_I, qI2) * T_M - r_I * T_S,
            T_M - T_S,
        ]
    )


def slider_exprs(q: tuple[sp.Expr, ...] = Q) -> tuple[sp.Expr, SliderExpressions]:
    """``x_t(q)`` and the slider quantities of eq. 2-6 for it (see :mod:`tendon_model.slider`)."""
    x_t = slider_run_displacement(q)
    return x_t, slider_expressions(x_t, P["K"], P["k_s"], P["T_pt"], P["x_max"])


def actuation_exprs(q: tuple[sp.Expr, ...] = Q) -> sp.Matrix:
    """Eq. 1 with ``T_s`` replaced by the slider model: functions of ``q`` and ``T_M``, shape (5, 1)."""
    _, sl = slider_exprs(q)
    return actuation_from_tensions_exprs(q).subs(T_S, sl.T_s)


# the tendon path and transmission friction


class RunPiece(NamedTuple):
    """One piece of the tendon's path, in order from the motor to the slider.

    Attributes
    ----------
    name : str
        What the piece is (e.g. ``"MP1 direct"``).
    side : {"motor", "crawler", "slider"}
        ``"motor"``: the piece's length enters ``L_m``; ``"slider"``: it enters
        ``x_t``; ``"crawler"``: a turn of the belt on finger 2's DP (no length).
    length : sympy.Expr
        Its contribution to ``L_m`` (motor side) or to ``x_t`` (slider side), m.
    wrap : sympy.Expr
        The angle the tendon turns through on the piece's routing points or
        pulley, rad (the capstan angle).
    """

    name: str
    side: str
    length: sp.Expr
    wrap: sp.Expr


def direct_run_wrap(theta: sp.Expr) -> sp.Expr:
    """Wrap angle of a direct run, ``|theta|``, rad: ``|theta|/2`` at each of its two routing points.

    The tendon reaches routing point ``A`` along the proximal link and leaves
    ``B`` along the distal link (both at the offset ``R`` from the joint line);
    in between it follows the chord ``A -> B``. Its direction therefore turns
    by ``theta/2`` at ``A`` and ``theta/2`` at ``B`` (:func:`verify_wraps`
    proves it from :func:`direct_run_points`), ``|theta|`` in all.
    """
    return sp.Abs(theta)


def pulley_run_wrap(theta: sp.Expr, flexing: bool = False, at_rest: sp.Expr = sp.S.Zero) -> sp.Expr:
    """Wrap angle of a pulley run, rad.

    A run wrapped on a joint-centred pulley of radius ``r`` between a straight
    part fixed to one link and a straight part fixed to the other has the
    length ``const + r*wrap``, so its length function fixes how the wrap
    changes: ``d(wrap)/d(theta) = -(moment arm)/r``.

    * ``flexing=False`` (the run pays out as the joint flexes, length
      ``+r*theta``): the wrap grows with flexion, ``|at_rest + theta|``; the IP
      pulleys are tangent at full extension (``at_rest = 0``).
    * ``flexing=True`` (flexion takes the run in, length ``-r*theta``): the
      wrap *shrinks* with flexion, ``|at_rest - theta|``. For the MP pulleys
      ``at_rest`` is the turn from the PP at extension onto the palm's line,
      ``theta_ofs - pi/2``: past that flexion the run would leave the pulley
      (``|.|`` continues it, like the signed chord of a direct run).

    Parameters
    ----------
    theta : sympy.Expr
        Joint flexion, rad.
    flexing : bool
        The pulley's moment arm is ``+r`` (see :func:`pulley_run_length`).
    at_rest : sympy.Expr
        The wrap at ``theta = 0``, rad.
    """
    return sp.Abs(at_rest - theta) if flexing else sp.Abs(at_rest + theta)


def tendon_path(q: tuple[sp.Expr, ...] = Q) -> tuple[RunPiece, ...]:
    """The tendon's path from the motor to the slider: the pieces and their wrap angles.

    The same routing that gives the moment arms (:func:`motor_run_length`,
    :func:`slider_run_displacement` are sums of these lengths) gives the wrap
    angles. Both ends of the tendon (the motor, the slider) and the crossing
    between the fingers are taken to run along the palm's line, which the PP
    at full extension stands ``theta_ofs - pi/2`` above (an assumption: the
    paper does not draw the palm's routing). So the tendon turns

    * onto each MP's direct run from the palm's line, ``theta_ofs - pi/2``
      ("motor entry" on finger 1, "palm" on finger 2), and off each MP's
      pulley run back onto it: ``|theta_ofs - pi/2 - theta_M|`` (a flexing
      pulley unwraps as the joint flexes, :func:`pulley_run_wrap`);
    * at each IP by ``|theta_I|`` twice (direct run, extension-side pulley);
    * once round each DP: finger 1's tendon reverses on the DP (``pi``) from
      the flexion side onto the extension side; on finger 2 the flexion-side
      run is the crawler's contact face, which turns round the DP tip (``pi``)
      onto the extension-side return pass.

    The reversal is one ``pi`` per finger: the tendon heads out along the PP
    and back along it, so its turns on a finger sum to ``pi`` (``+theta_I``
    at the direct run, ``-theta_I`` at the pulley, the reversal between).

    Parameters
    ----------
    q : tuple of sympy.Expr
        State (theta_M1, theta_I1, theta_M2, theta_I2 in rad, theta_c in m).

    Returns
    -------
    tuple of RunPiece
        In path order, motor first. The crawler's contact face lies between
        the last ``"motor"`` piece and the ``"crawler"`` piece (the tip turn).
    """
    qM1, qI1, qM2, qI2, _qc = q
    R_M, R_I, r_I, r_M = P["R_M"], P["R_I"], P["r_I"], P["r_M"]
    palm = P["theta_ofs"] - sp.pi / 2
    zero = sp.S.Zero
    return (
        RunPiece("motor entry", "motor", zero, palm),
        RunPiece("MP1 direct", "motor", direct_run_length(R_M, qM1), direct_run_wrap(qM1)),
        RunPiece("IP1 direct", "motor", direct_run_length(R_I, qI1), direct_run_wrap(qI1)),
        RunPiece("DP1 reversal", "motor", zero, sp.pi),
        RunPiece(
            "IP1 pulley", "motor", pulley_run_length(r_I, qI1, flexing=False), pulley_run_wrap(qI1, False)
        ),
        RunPiece(
            "MP1 pulley", "motor", pulley_run_length(r_M, qM1, flexing=True), pulley_run_wrap(qM1, True, palm)
        ),
        RunPiece("palm", "motor", zero, palm),
        RunPiece("MP2 direct", "motor", direct_run_length(R_M, qM2), direct_run_wrap(qM2)),
        RunPiece("IP2 direct", "motor", direct_run_length(R_I, qI2), direct_run_wrap(qI2)),
        RunPiece("crawler tip turn", "crawler", zero, sp.pi),
        RunPiece(
            "IP2 pulley", "slider", pulley_run_length(r_I, qI2, flexing=False), pulley_run_wrap(qI2, False)
        ),
        RunPiece(
            "MP2 pulley",
            "slider",
            pulley_run_length(r_M, qM2, flexing=True),
            pulley_run_wrap(qM2, True, palm),
        ),
    )


#: Sliding direction of the tendon for quasi-statics: +1 towards the motor (tension
#: rising, closing), -1 towards the slider (releasing), 0 frictionless.
SIGMA = sp.Symbol("sigma", real=True)
#: Belt speed ``d theta_c / dt`` (towards the palm, i.e. the tendon towards the motor), m/s.
DTHETA_C = sp.Symbol("dtheta_c", real=True)
# The simulator's regularization constants V_EPS (m/s) and W_EPS (rad/s) live in tendon_model.scalar.


def tension_profile(q: tuple[sp.Expr, ...], directions: tuple[sp.Expr, ...]) -> dict[str, sp.Expr]:
    """Capstan tension factors along the path for given sliding directions.

    The tension falls by ``exp(-mu_t*s*phi)`` across a wrap ``phi`` that the
    tendon slides over in direction ``s`` (``+1`` towards the motor). A piece
    acts on its joint with the tension half-way through its wrap: for a direct
    run that is exactly the chord's tension (between its two routing points);
    for a pulley it is the mean of the two ends to second order in ``mu_t*phi``.

    Parameters
    ----------
    q : tuple of sympy.Expr
        State.
    directions : tuple of sympy.Expr
        One sliding direction per piece of :func:`tendon_path` (in ``[-1, 1]``).

    Returns
    -------
    dict
        ``"factor"``: per piece, tension / ``T_m`` (motor side) or / ``T_s``
        (slider side) at the piece; ``"belt_motor"``: tension at the motor end
        of the crawler's contact face (after finger 2's IP direct run) per
        ``T_m``; ``"belt_slider"``: tension at its tip end (before the tip
        turn, seen from the slider) per ``T_s``. All dimensionless.
    """
    path = tendon_path(q)
    mu = P["mu_t"]
    if len(directions) != len(path):
        raise ValueError(f"need {len(path)} directions, got {len(directions)}")
    factor: list[sp.Expr] = [sp.S.One] * len(path)
    acc = sp.S.Zero
    i_tip = next(i for i, pc in enumerate(path) if pc.name == "crawler tip turn")
    for i, pc in enumerate(path[:i_tip]):
        factor[i] = sp.exp(-mu * (acc + directions[i] * pc.wrap / 2))
        acc += directions[i] * pc.wrap
    # The contact face follows finger 2's flexion-side direct run: its motor end carries the
    # tension after every motor-side wrap; the tip turn lies between the face and the slider.
    belt_motor = sp.exp(-mu * acc)
    acc = sp.S.Zero
    for i in range(len(path) - 1, i_tip, -1):
        pc = path[i]
        factor[i] = sp.exp(mu * (acc + directions[i] * pc.wrap / 2))
        acc += directions[i] * pc.wrap
    belt_slider = sp.exp(mu * (acc + directions[i_tip] * path[i_tip].wrap))
    return {"factor": factor, "belt_motor": belt_motor, "belt_slider": belt_slider}


def _friction_actuation(q: tuple[sp.Expr, ...], directions: tuple[sp.Expr, ...]) -> sp.Matrix:
    path = tendon_path(q)
    prof = tension_profile(q, directions)
    rows = []
    for v in q[:4]:
        t = sp.S.Zero
        for pc, f in zip(path, prof["factor"], strict=True):
            if pc.side == "crawler" or pc.length == 0:
                continue
            T = T_M if pc.side == "motor" else T_S
            t -= sp.diff(pc.length, v) * T * f
        rows.append(t)
    rows.append(T_M * prof["belt_motor"] - T_S * prof["belt_slider"])
    return sp.Matrix(rows)


@lru_cache(maxsize=1)
def actuation_friction_exprs() -> sp.ImmutableMatrix:
    """Eq. 1 with capstan friction, one sliding direction :data:`SIGMA` for the whole tendon, shape (5, 1).

    Functions of :data:`Q`, :data:`T_M` (at the motor), :data:`T_S` (at the
    slider), :data:`SIGMA` and :data:`PARAMS` (``mu_t`` among them). With
    ``mu_t = 0`` (or ``sigma = 0``) every factor is 1 and the rows are
    :func:`actuation_from_tensions_exprs`. Quasi-statics: ``sigma = +1``
    while the tension rises (the tendon slides towards the motor), ``-1``
    while it falls.
    """
    n = len(tendon_path(Q))
    return sp.ImmutableMatrix(_friction_actuation(Q, (SIGMA,) * n))


def sliding_velocities(q: tuple[sp.Expr, ...] = Q, dq: tuple[sp.Expr, ...] = DQ) -> list[sp.Expr]:
    """The tendon's speed over each piece of :func:`tendon_path`, towards the motor, m/s.

    The tendon is inextensible, so its speed changes along the path by the rate
    at which each piece's length changes. At the crawler it moves with the
    belt, :data:`DTHETA_C` (towards the palm = towards the motor). Going back
    towards the motor every motor-side piece of length ``l`` adds ``-dl/dt``;
    going on towards the slider every slider-side piece adds its ``d x_t``
    rate. Each piece is given the speed half-way along it.
    """
    path = tendon_path(q)
    rate = lambda e: sum((sp.diff(e, a) * b for a, b in zip(q[:4], dq, strict=True)), sp.S.Zero)  # noqa: E731
    u: list[sp.Expr] = [DTHETA_C] * len(path)
    i_tip = next(i for i, pc in enumerate(path) if pc.name == "crawler tip turn")
    acc = DTHETA_C
    for i in range(i_tip - 1, -1, -1):
        r = rate(path[i].length)
        u[i] = acc - r / 2
        acc = acc - r
    acc = DTHETA_C
    for i in range(i_tip + 1, len(path)):
        r = rate(path[i].length)
        u[i] = acc + r / 2
        acc = acc + r
    return u


@lru_cache(maxsize=1)
def actuation_friction_dynamic_exprs() -> tuple[sp.Expr, ...]:
    """Friction-aware eq. 1 for a simulator: sliding directions from the tendon's speed, smoothly.

    Each piece's direction is ``tanh(u / V_EPS)`` with ``u`` from
    :func:`sliding_velocities`, so it is a smooth function of the joint rates
    :data:`DQ` and the belt speed :data:`DTHETA_C`; the joints add Coulomb
    friction ``-tau_f*tanh(dtheta / W_EPS)``.

    Returns
    -------
    tuple of sympy.Expr
        ``(tau_M1, tau_I1, tau_M2, tau_I2, tau_c, a_m, a_s)``: the four joint
        torques (N m) including joint friction, the belt force (N), and the
        belt's tension factors ``a_m`` (contact-face tension per ``T_m``) and
        ``a_s`` (per ``T_s``), so that ``tau_c = a_m*T_m - a_s*T_s``.
    """
    u = sliding_velocities()
    dirs = tuple(sp.tanh(v / V_EPS) for v in u)
    tau = _friction_actuation(Q, dirs)
    prof = tension_profile(Q, dirs)
    jf = [-P["tau_f"] * sp.tanh(d / W_EPS) for d in DQ]
    return (*(tau[i] + jf[i] for i in range(4)), tau[4], prof["belt_motor"], prof["belt_slider"])


def joint_friction_exprs(direction: sp.Expr = SIGMA) -> sp.Matrix:
    """Coulomb joint friction for quasi-statics, N m, shape (4, 1), order (M1, I1, M2, I2).

    Along the loading path the MPs flex (``+direction``) while the IPs, held
    parallel by the stopper, extend (``theta_I = theta_ofs - theta_M``):
    friction ``-tau_f*direction`` on each MP and ``+tau_f*direction`` on each IP.
    """
    tf = P["tau_f"]
    return sp.Matrix([-tf * direction, tf * direction, -tf * direction, tf * direction])


def single_capstan(T_in: sp.Expr, mu: sp.Expr, phi: sp.Expr, direction: sp.Expr = 1) -> sp.Expr:
    """The capstan equation ``T_out = T_in*exp(-direction*mu*phi)``, N (for tests and docs)."""
    return T_in * sp.exp(-direction * mu * phi)


# springs, stopper, damping (eq. 7-10)


def stopper_coupling_expr(
    theta_M: sp.Expr, theta_I: sp.Expr, variant: Variant = DEFAULT_VARIANT, stopper: bool = True
) -> sp.Expr:
    """The coupling torque ``tau_p`` of the IP spring and parallel-link stopper, N m.

    ``theta~_I = theta_ofs - theta_M`` is the parallel limit. Above it
    (flexed beyond parallel) the pretensioned IP extension spring acts:
    ``-k_e*(theta_I - theta~_I + theta_e_ofs)``. Below it the stopper acts,
    as ``-K'*(theta_I - theta~_I)`` (resists extension past parallel), or as
    printed ``+K'*(theta_I - theta~_I)`` with ``variant.literal_stopper``.
    ``stopper=False`` returns the spring branch everywhere (for simulators
    that enforce the stop as a constraint).
    """
    k_e, th_e, K_stop = P["k_e"], P["theta_e_ofs"], P["K_stop"]
    dev = theta_I - (P["theta_ofs"] - theta_M)
    spring = -k_e * (dev + th_e)
    if not stopper:
        return spring
    stop = (K_stop if variant.literal_stopper else -K_stop) * dev
    return sp.Piecewise((spring, dev > 0), (stop, True))


def passive_torque_exprs(
    variant: Variant = DEFAULT_VARIANT,
    stopper: bool = True,
    q: tuple[sp.Expr, ...] = Q,
    dq: tuple[sp.Expr, ...] = DQ,
) -> sp.Matrix:
    """Springs, stopper and damping of eq. 7-10 for the four joints, N m, shape (4, 1).

    Order (M1, I1, M2, I2). Each finger: ``tau_I = tau_p - K''*dtheta_I``,
    ``tau_M = tau_p - k_e*(theta_M + theta_e_ofs) - K''*dtheta_M`` (the IP
    spring spans DP and parallel link, so ``tau_p`` loads the MP too);
    ``theta_ofs`` replaces ``theta_e_ofs`` in the MP term with
    ``variant.literal_mp_spring``.
    """
    k_e, K_d = P["k_e"], P["K_damp"]
    mp_ofs = P["theta_ofs"] if variant.literal_mp_spring else P["theta_e_ofs"]
    out = []
    for qM, qI, dM, dI in ((q[0], q[1], dq[0], dq[1]), (q[2], q[3], dq[2], dq[3])):
        tau_p = stopper_coupling_expr(qM, qI, variant, stopper)
        out += [tau_p - k_e * (qM + mp_ofs) - K_d * dM, tau_p - K_d * dI]
    return sp.Matrix(out)


def joint_torque_exprs(variant: Variant = DEFAULT_VARIANT) -> sp.Matrix:
    """Net torques of eq. 9-10 plus the crawler force: shape (5, 1), N m (joints) and N (crawler).

    Functions of ``Q``, ``DQ``, ``T_M`` and :data:`PARAMS`; ``T_s`` is the
    slider model's.
    """
    tau = actuation_exprs()
    pas = passive_torque_exprs(variant)
    return sp.Matrix([tau[i] + pas[i] for i in range(4)] + [tau[4]])


@lru_cache(maxsize=8)
def design_derivative_exprs(variant: Variant = DEFAULT_VARIANT) -> dict[str, sp.Matrix]:
    """``d(joint torques)/d(parameter)`` for every name in :data:`PARAM_NAMES`, each shape (5, 1).

    Piecewise branches differentiate branch by branch (the derivative at a
    switching surface is that of the branch selected there).
    """
    tau = joint_torque_exprs(variant)
    return {n: tau.diff(s) for n, s in zip(PARAM_NAMES, PARAMS, strict=True)}


# proofs


def verify_direct_run() -> dict[str, bool]:
    """Check the direct-run derivation symbolically.

    Returns
    -------
    dict of str to bool
        ``chord``: the signed length squared equals ``|A - B|^2``;
        ``chord_sign``: it is positive where the points have not yet met
        (``theta < pi/2``); ``arm_squared``: ``(-dL/dtheta)^2 - R^2*(1 + sin)``
        simplifies to 0; ``arm_sign``: ``-dL/dtheta > 0`` on
        ``(-pi/2, 3*pi/2)``, so the arm is ``+R*sqrt(1 + sin(theta))`` there;
        ``arm_extension``: the arm at ``theta = 0`` is ``R``.
    """
    R = sp.Symbol("R", positive=True)
    th = sp.Symbol("theta", real=True)
    A, B = direct_run_points(R, th)
    L = direct_run_length(R, th)
    arm = direct_run_moment_arm(R, th)
    d2 = (A - B).dot(A - B)
    dom = sp.Interval.open(-sp.pi / 2, 3 * sp.pi / 2)
    return {
        "chord": sp.simplify(sp.expand_trig(L**2 - d2)) == 0,
        "chord_sign": sp.solveset(L / R <= 0, th, sp.Interval.open(-sp.pi / 2, sp.pi / 2)) is sp.S.EmptySet,
        "arm_squared": sp.simplify(arm**2 - R**2 * (1 + sp.sin(th))) == 0,
        "arm_sign": sp.solveset(arm / R <= 0, th, dom) is sp.S.EmptySet,
        "arm_extension": sp.simplify(arm.subs(th, 0) - R) == 0,
    }


def verify_actuation() -> dict[str, bool]:
    """Check that the virtual-work actuation equals the paper's printed eq. 1.

    Returns
    -------
    dict of str to bool
        ``eq1``: every row of :func:`actuation_from_tensions_exprs` equals the
        printed row (the square-root rows via the direct-run identity, shown
        as ``simplify(derived**2 - printed**2) == 0`` for the ``T_m``
        coefficient, whose sign both share on the domain); ``T_s_column``: the
        ``T_s`` column is ``-grad x_t``; ``x_ofs``: ``x_t`` vanishes in the
        initial pose and ``x_ofs = -r_I*theta_ofs``.
    """
    derived = actuation_from_tensions_exprs()
    printed = actuation_paper_exprs()
    ok_rows = True
    for i in range(5):
        d_m, p_m = derived[i].coeff(T_M), printed[i].coeff(T_M)
        d_s, p_s = derived[i].coeff(T_S), printed[i].coeff(T_S)
        # The pulley part of the T_m coefficient is exact; the direct-run part
        # is compared through its square (the sign is settled by verify_direct_run).
        pulley = {0: P["r_M"], 1: -P["r_I"]}.get(i, 0)
        if i < 4:
            sq = sp.simplify(sp.expand_trig((d_m - pulley) ** 2 - (p_m - pulley) ** 2))
            ok_rows &= sq == 0
        else:
            ok_rows &= sp.simplify(d_m - p_m) == 0
        ok_rows &= sp.simplify(d_s - p_s) == 0
        ok_rows &= sp.simplify(derived[i] - d_m * T_M - d_s * T_S) == 0
    x_t = slider_run_displacement()
    grad = [-sp.diff(x_t, v) for v in Q]
    col = [derived[i].coeff(T_S) for i in range(5)]
    q0 = {theta_M1: 0, theta_M2: 0, theta_I1: P["theta_ofs"], theta_I2: P["theta_ofs"], theta_c: 0}
    return {
        "eq1": bool(ok_rows),
        "T_s_column": all(sp.simplify(a - b) == 0 for a, b in zip(col, grad, strict=True)),
        "x_ofs": sp.simplify(x_t.subs(q0)) == 0 and sp.simplify(x_offset() + P["r_I"] * P["theta_ofs"]) == 0,
    }


def verify_wraps() -> dict[str, bool]:
    """Check the wrap angle of a direct run from its routing points (sympy).

    Returns
    -------
    dict of str to bool
        ``at_A``, ``at_B``: the turn of the tendon's direction at routing point
        ``A`` (arriving along the proximal link, direction ``(0, -1)`` in the
        joint frame) and at ``B`` (leaving along the distal link,
        ``(sin theta, -cos theta)``) has cosine ``cos(theta/2)``: shown as
        ``(d . c)^2 - cos(theta/2)^2 |c|^2 == 0`` with ``c = B - A`` (symbolic),
        and ``d . c > 0`` for ``0 < theta < pi/2`` (``solveset`` of ``<= 0`` is
        empty there). So the run wraps ``theta/2 + theta/2 = theta``.
    """
    R = sp.Symbol("R", positive=True)
    th = sp.Symbol("theta", real=True)
    A, B = direct_run_points(R, th)
    c = B - A
    n2 = c.dot(c)
    out = {}
    for key, dot in (
        ("at_A", sp.Matrix([0, -1]).dot(c)),
        ("at_B", c.dot(sp.Matrix([sp.sin(th), -sp.cos(th)]))),
    ):
        sq = sp.simplify(sp.expand_trig(dot**2 - sp.cos(th / 2) ** 2 * n2)) == 0
        pos = sp.solveset(sp.simplify(dot / R) <= 0, th, sp.Interval.open(0, sp.pi / 2)) is sp.S.EmptySet
        out[key] = bool(sq and pos)
    return out
