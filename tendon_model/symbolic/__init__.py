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

Modules: :mod:`.symbols` (the symbols and variants), :mod:`.routing` (runs,
wraps, the tendon path), :mod:`.transmission` (the two runs, eq. 1),
:mod:`.capstan` (transmission friction), :mod:`.passive` (eq. 7-10, net
torques, design derivatives), :mod:`.proofs` (the symbolic checks). Every
public name is importable from :mod:`tendon_model.symbolic` itself (and so are the
state's symbols one by one and the cached derivation steps that benchmarks clear).
"""

from __future__ import annotations

from ..friction import V_EPS, W_EPS
from .capstan import _friction_actuation as _friction_actuation
from .capstan import (
    actuation_friction_dynamic_exprs,
    actuation_friction_exprs,
    joint_friction_exprs,
    single_capstan,
    sliding_velocities,
    tension_profile,
)
from .passive import design_derivative_exprs, joint_torque_exprs, passive_torque_exprs, stopper_coupling_expr
from .proofs import verify_actuation, verify_direct_run, verify_wraps
from .routing import (
    RunPiece,
    direct_run_length,
    direct_run_moment_arm,
    direct_run_points,
    direct_run_wrap,
    pulley_run_length,
    pulley_run_wrap,
    tendon_path,
)
from .symbols import (
    DEFAULT_VARIANT,
    DQ,
    DTHETA_C,
    PARAM_NAMES,
    PARAMS,
    SIGMA,
    T_M,
    T_S,
    P,
    Q,
    Variant,
)
from .symbols import theta_c as theta_c
from .symbols import theta_I1 as theta_I1
from .symbols import theta_I2 as theta_I2
from .symbols import theta_M1 as theta_M1
from .symbols import theta_M2 as theta_M2
from .transmission import _virtual_work_actuation as _virtual_work_actuation
from .transmission import _x_t_without_offset as _x_t_without_offset
from .transmission import (
    actuation_exprs,
    actuation_from_tensions_exprs,
    actuation_paper_exprs,
    motor_run_length,
    slider_exprs,
    slider_run_displacement,
    x_offset,
)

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
