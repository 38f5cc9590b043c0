"""The constrained equilibrium problem of the two fingers: forces, unilateral constraints, crawler condition.

The hand's quasi-static state is the joint vector ``z = (theta_M1, theta_I1,
theta_M2, theta_I2)`` (rad). At equilibrium the generalized forces balance::

    Q(z) + sum_i lambda_i * grad g_i(z) = 0,     g_i(z) >= 0,  lambda_i >= 0,  lambda_i * g_i(z) = 0

where ``Q`` is the tendon torque of eq. 1 (from :mod:`tendon_model.compiled`)
plus the extension springs (spring branch, no stiff gain), and the nine
unilateral constraints are (:data:`CONSTRAINTS`):

0. ``theta_M1 >= 0`` (MP hard stop, finger 1),
1. ``theta_M1 + theta_I1 - theta_ofs >= 0`` (parallel-link stopper, finger 1),
2. ``theta_M2 >= 0``, 3. the stopper of finger 2,
4. ``gap(z) >= 0``: the distal ends of the two DP inner faces (where the
   straight face meets the tip arc) may not cross horizontally
   (finger-finger contact, frictionless: the contact force is horizontal,
   which is exact for the mirror-symmetric free closing). This is the
   innermost point of a DP that is vertical or tilted inwards by at most
   90 degrees; beyond, results are flagged ``in_range=False``;
5. ``theta_M_max - theta_M1 >= 0`` (MP range stop, finger 1),
6. ``theta_I_max - theta_I1 >= 0`` (IP range stop, finger 1),
7. and 8. the same for finger 2.

The range stops (5-8) are the mechanism's joint ranges of
:func:`tendon_model.kinematics.in_joint_range`, the ones the simulator
enforces; they always come last, after the contact rows (one finger-finger
row, or two centre-line rows with ``midline``), see :func:`constraint_names`.

A :class:`HandProblem` fixes the designs, the tension and the crawler
condition; :mod:`tendon_model.statics.solvers` finds its equilibrium.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import kinematics
from ..errors import UnknownKeyError
from ._model import PairedBatch, act, free_tension, joint_dim, slider, springs

__all__ = [
    "CONSTRAINTS",
    "CRAWLER_MODES",
    "RANGE_CONSTRAINTS",
    "HandProblem",
    "check_crawler",
    "constraint_names",
    "constraints",
    "full_state",
    "hand_forces",
    "initial_active_set",
    "slider_tension",
]

#: The four range stops, always the last four constraints of a problem.
RANGE_CONSTRAINTS: tuple[str, ...] = ("mp_max_1", "ip_max_1", "mp_max_2", "ip_max_2")
#: The nine unilateral constraints, in the order of the constraint axis (see the module notes).
CONSTRAINTS: tuple[str, ...] = (
    "mp_stop_1",
    "stopper_1",
    "mp_stop_2",
    "stopper_2",
    "finger_contact",
    *RANGE_CONSTRAINTS,
)
#: The crawler conditions of a problem (see :func:`check_crawler`).
CRAWLER_MODES: tuple[str, ...] = ("free", "blocked")


def check_crawler(crawler: str) -> str:
    """The name of a crawler mode, checked against :data:`CRAWLER_MODES`.

    Parameters
    ----------
    crawler : {"free", "blocked"}
        ``"free"``: massless frictionless belt, ``T_s = T_m``; ``"blocked"``:
        the belt is held at a given ``theta_c`` and ``T_s`` follows the slider law.

    Returns
    -------
    str
        ``crawler`` unchanged.

    Raises
    ------
    UnknownKeyError
        ``crawler`` is not one of :data:`CRAWLER_MODES` (the message lists them).
    """
    if crawler not in CRAWLER_MODES:
        raise UnknownKeyError("crawler mode", crawler, CRAWLER_MODES)
    return crawler


@dataclass(frozen=True)
class HandProblem:
    """What is fixed while the joints find their equilibrium.

    Attributes
    ----------
    db : PairedBatch
        N designs, paired with the leading axis of every state array.
    T_m : numpy.ndarray
        Motor-side tension, N, broadcasting against the state shape ``(N,) + S'``.
    crawler : {"free", "blocked"}
        ``"free"``: massless frictionless belt, ``T_s = T_m``. ``"blocked"``:
        the belt is held at ``theta_c`` and ``T_s`` follows the slider law.
    theta_c : numpy.ndarray
        Belt displacement for ``"blocked"``, m (ignored when free).
    """

    db: PairedBatch
    T_m: np.ndarray
    crawler: str = "free"
    theta_c: np.ndarray | float = 0.0
    midline: bool = False
    """Replace the DP-DP contact by two centre-line constraints (see :func:`constraints`)."""

    @property
    def n_constraints(self) -> int:
        """9 (DP-DP contact) or 10 (two centre-line rows instead), see :func:`constraint_names`."""
        return len(constraint_names(self.midline))

    @property
    def contact_slice(self) -> slice:
        """Where the contact rows (finger-finger or the two centre-line rows) sit in the constraint axis."""
        return slice(4, self.n_constraints - len(RANGE_CONSTRAINTS))

    @property
    def range_slice(self) -> slice:
        """Where the four range stops (:data:`RANGE_CONSTRAINTS`) sit in the constraint axis."""
        return slice(self.n_constraints - len(RANGE_CONSTRAINTS), self.n_constraints)


def constraint_names(midline: bool = False) -> tuple[str, ...]:
    """Names of the constraint axis, in order.

    Parameters
    ----------
    midline : bool
        With the two centre-line rows instead of the finger-finger contact.

    Returns
    -------
    tuple of str
        :data:`CONSTRAINTS` (9 names), or with ``"finger_contact"`` replaced by
        ``"midline_1", "midline_2"`` (10 names).
    """
    if not midline:
        return CONSTRAINTS
    return (*CONSTRAINTS[:4], "midline_1", "midline_2", *RANGE_CONSTRAINTS)


def full_state(z: np.ndarray, theta_c: np.ndarray | float) -> np.ndarray:
    """``(theta_M1, theta_I1, theta_M2, theta_I2, theta_c)`` from the joint vector."""
    tc = np.broadcast_to(np.asarray(theta_c, dtype=float), z.shape[:-1])
    return np.concatenate([z, tc[..., None]], axis=-1)


def slider_tension(pb: HandProblem, q: np.ndarray) -> np.ndarray:
    """``T_s`` at full states ``q``: ``T_m`` (free crawler) or the slider law (blocked), N."""
    if pb.crawler == "free":
        return free_tension(pb.db, q, pb.T_m)
    return slider(pb.db, q).T_s


def hand_forces(pb: HandProblem, z: np.ndarray) -> np.ndarray:
    """Generalized forces ``Q(z)`` (tendon + springs, no constraint reactions), shape ``z.shape``, N m."""
    q = full_state(z, pb.theta_c)
    T_s = slider_tension(pb, q)
    return act(pb.db, q, pb.T_m, T_s)[..., :4] + springs(pb.db, q)


def _gap_point(db: PairedBatch, q: np.ndarray):
    nd = joint_dim(q)
    s_end = db.column("l_D", nd) - db.column("tip_radius", nd)
    return s_end


def constraints(db: PairedBatch, z: np.ndarray, theta_c: np.ndarray | float = 0.0, midline: bool = False):
    """Constraint values ``g`` (shape ``S + (C,)``) and gradients ``G`` (``S + (C, 4)``).

    Units: rad for the stops, m for the finger-finger gap (horizontal distance
    between the distal ends of the DP inner faces, finger 1 minus finger 2).
    With ``midline`` (C = 10) the gap is replaced by two constraints keeping each
    DP's distal face end on its own side of the hand's centre line, ``x1 >= 0``
    and ``-x2 >= 0``: a stand-in, when the fingers close unequally, for the
    other finger or an object between them (the model has no link-link
    collisions), which otherwise let one finger sweep through the palm.
    The last four rows are the range stops ``theta_M_max - theta_M >= 0`` and
    ``theta_I_max - theta_I >= 0`` of fingers 1 and 2 (rad).
    """
    q = full_state(z, theta_c)
    nd = joint_dim(q)
    th = db.column("theta_ofs", nd)
    s_end = _gap_point(db, q)
    # The distal end of the DP inner face is its innermost point while the DP is
    # vertical or tilted inwards (phi in [0, pi/2], the range statics reports as valid).
    p1 = kinematics.dp_inner_point(db, q, 1, s_end)
    p2 = kinematics.dp_inner_point(db, q, 2, s_end)
    x1, J1 = p1[..., 0], kinematics.contact_jacobian(db, q, 1, "D", s_end)[..., 0, :]
    x2, J2 = p2[..., 0], kinematics.contact_jacobian(db, q, 2, "D", s_end)[..., 0, :]
    m_max, i_max = db.column("theta_M_max", nd), db.column("theta_I_max", nd)
    last = (x1, -x2) if midline else (x1 - x2,)
    g = np.stack(
        np.broadcast_arrays(
            z[..., 0],
            z[..., 0] + z[..., 1] - th,
            z[..., 2],
            z[..., 2] + z[..., 3] - th,
            *last,
            m_max - z[..., 0],
            i_max - z[..., 1],
            m_max - z[..., 2],
            i_max - z[..., 3],
        ),
        axis=-1,
    )
    k = 4 + len(last)
    G = np.zeros(z.shape[:-1] + (k + 4, 4))
    G[..., 0, 0] = 1.0
    G[..., 1, 0:2] = 1.0
    G[..., 2, 2] = 1.0
    G[..., 3, 2:4] = 1.0
    G[..., 4, 0:2] = J1
    if midline:
        G[..., 5, 2:4] = -J2
    else:
        G[..., 4, 2:4] = -J2
    for j in range(4):
        G[..., k + j, j] = -1.0
    return g, G


def initial_active_set(shape: tuple[int, ...], n_constraints: int = len(CONSTRAINTS)) -> np.ndarray:
    """Active set of the initial pose: both MP stops and both stoppers, shape ``shape + (C,)``."""
    a = np.zeros(shape + (n_constraints,), dtype=bool)
    a[..., :4] = True
    return a
