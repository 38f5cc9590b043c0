"""The tendon's routing, piece by piece: direct runs and pulley runs, their lengths and wrap angles.

A *direct* run crosses a joint between two routing points at distance
``sqrt(2)*R`` from the joint centre (moment arm ``R*sqrt(1 + sin(theta))``,
derived in :func:`direct_run_moment_arm`); a *pulley* run wraps a pulley of
radius ``r``. :func:`tendon_path` lists the pieces from the motor to the
slider with their lengths (m) and wrap angles (rad); the transmission
(:mod:`~tendon_model.symbolic.transmission`) and the capstan friction
(:mod:`~tendon_model.symbolic.capstan`) are both built on it.
"""

from __future__ import annotations

from typing import NamedTuple

import sympy as sp

from .symbols import P, Q

__all__ = [
    "direct_run_points",
    "direct_run_length",
    "direct_run_moment_arm",
    "pulley_run_length",
    "RunPiece",
    "tendon_path",
    "direct_run_wrap",
    "pulley_run_wrap",
]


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


# the tendon path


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
