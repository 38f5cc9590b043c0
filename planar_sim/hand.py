"""The two fingers, the palm and the crawler belt as Pymunk bodies.

Pymunk units are mm, g, s (see :mod:`planar_sim.world`). Each link is a body
whose origin sits on its proximal joint and whose local x axis runs along the
link, so a body's angle *is* the link's absolute direction ``alpha`` of
:func:`tendon_model.kinematics.link_angles`. Links are ``link_thickness``
thick, centred on the joint line; a DP ends in a semicircle of radius
``tip_radius`` ``l_D`` from the IP.

Joints: pivot joints at the MPs (palm-PP) and IPs (PP-DP); rotary limit joints
for the mechanism's ranges, ``0 <= theta_M <= design.theta_M_max`` at the MPs and
``theta_I <= design.theta_I_max`` at the IPs, and for the parallel-link stopper,
written between the DP and the palm (the DP cannot turn outwards past
vertical, ``theta_M + theta_I >= theta_ofs``): constraints, because stiff penalty
torques were measured to fail where constraints hold. The belt body of the crawler rides on
finger 2's DP (see :mod:`planar_sim.crawler`).

Collisions: every pair of parts that can touch in the hardware touches here.
The two fingers' links collide with each other; every link, the belt and the
palm collide with the object and the ground; the DPs and the belt collide
with the palm. A PP overlaps the palm at its own MP joint, so the PP meets the
palm through a *guard*, a copy of the PP's capsule that starts far enough from
the joint to clear the palm at every flexion up to ``theta_M_max`` and collides
with the palm only: a PP pushed past its range stop runs into the palm's body.
A link does not collide with its neighbour on the same finger (they overlap at
the joint; the IP range stop is where the DP would meet its own PP).

Link masses come from ``TrialProtocol.finger_density`` (600 kg/m^3: PLA,
1240 kg/m^3, printed at roughly half infill) times the link's area and the
out-of-plane width ``finger_depth`` (30 mm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pymunk

from tendon_model.design import GripperDesign

from .crawler import BELT_PROUD
from .protocol import TrialProtocol

__all__ = [
    "Hand",
    "build_hand",
    "LINK_NAMES",
    "GROUND_FILTER",
    "OBJECT_FILTER",
    "guard_start",
]

#: Names of the hand's parts, as used in contact reports.
LINK_NAMES: tuple[str, ...] = ("palm", "PP1", "DP1", "PP2", "DP2", "belt")

_PALM, _PP1, _DP1, _PP2, _DP2, _GUARD, _OBJECT, _GROUND = (1 << i for i in range(8))
_ALL = pymunk.ShapeFilter.ALL_MASKS()


def _filter(category: int, *no: int) -> pymunk.ShapeFilter:
    mask = _ALL
    for c in no:
        mask &= ~c
    return pymunk.ShapeFilter(categories=category, mask=mask)


_PALM_FILTER = _filter(_PALM, _PALM, _PP1, _PP2)
_PP1_FILTER = _filter(_PP1, _PALM, _PP1, _DP1, _GUARD)
_DP1_FILTER = _filter(_DP1, _PP1, _DP1, _GUARD)
_PP2_FILTER = _filter(_PP2, _PALM, _PP2, _DP2, _GUARD)
_DP2_FILTER = _filter(_DP2, _PP2, _DP2, _GUARD)
_GUARD_FILTER = pymunk.ShapeFilter(categories=_GUARD, mask=_PALM)
#: Filter of the object's shape: it touches every part of the hand but the PP guards.
OBJECT_FILTER = _filter(_OBJECT, _GUARD)
#: Filter of the ground: like the object.
GROUND_FILTER = _filter(_GROUND, _GUARD)

_MM = 1e3
_KG = 1e3
_BIG = 1e3  # rad: an effectively open side of a rotary limit
_GUARD_MARGIN = math.radians(1.0)  # the guard meets the palm 1 degree past theta_M_max


def guard_start(design: GripperDesign) -> float:
    """Distance from the MP joint at which a PP's palm guard starts, m.

    The palm and the PP are capsules of thickness ``t = link_thickness`` meeting
    at the MP joint. At flexion ``theta_M`` the PP makes the angle
    ``phi = theta_ofs + pi/2 - theta_M`` with the palm's inward direction, and a
    point of its axis at distance ``s`` from the joint lies ``s*sin(phi)`` from
    the palm's axis while ``phi < 90`` degrees (a PP pointing outwards cannot
    reach the palm, which lies between the MP joints). The guard starts at
    ``t / sin(phi_max - 1 deg)``, so it meets the palm 1 degree past the range
    stop, or at ``phi = 89`` degrees when the stop leaves the PP pointing outwards.

    Parameters
    ----------
    design : GripperDesign

    Returns
    -------
    float
        m; ``inf`` when the guard would start beyond the PP's end (no guard).
    """
    phi = design.theta_ofs + math.pi / 2 - design.theta_M_max - _GUARD_MARGIN
    if phi <= 0.0:
        return math.inf
    s = design.link_thickness / math.sin(min(phi, math.pi / 2 - _GUARD_MARGIN))
    return s if s < design.l_P else math.inf


@dataclass
class Hand:
    """Handles to the hand's bodies, shapes and constraints (Pymunk units: mm, g, s).

    Attributes
    ----------
    palm, pp1, dp1, pp2, dp2, belt : pymunk.Body
        The palm (kinematic), the links, and the crawler's belt body.
    shape_link : dict
        Maps each hand shape to its name in :data:`LINK_NAMES`.
    pivots : list of (pymunk.Body, tuple, pymunk.Body)
        ``(parent, parent_anchor_mm, child)`` of each pivot, for the joint-gap check.
    belt_offset : float
        Distance of the belt body's origin from the IP along the DP axis, mm.
    tip_centre : float
        Distance of the tip-arc centre from the IP, mm.
    alpha0 : tuple of float
        Body angles (alpha_P1, alpha_D1, alpha_P2, alpha_D2) at the start, rad.
    belt_joints : list of pymunk.Constraint
        The belt body's groove and gear joints (and its pin when blocked).
    mp_flex_max : float
        Upper end of the MP range of this hand, ``design.theta_M_max``, rad.
    ip_flex_max : float
        Upper end of the IP range, ``design.theta_I_max``, rad.
    belt_arc : pymunk.Circle or None
        The belt's tip-circle shape (on the belt body), whose ``surface_velocity`` the trial sets
        when ``TrialProtocol.belt_tip_tangential`` is on.
    """

    palm: pymunk.Body
    pp1: pymunk.Body
    dp1: pymunk.Body
    pp2: pymunk.Body
    dp2: pymunk.Body
    belt: pymunk.Body
    shape_link: dict = field(default_factory=dict)
    pivots: list = field(default_factory=list)
    belt_offset: float = 0.0
    tip_centre: float = 0.0
    alpha0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    belt_joints: list = field(default_factory=list)
    mp_flex_max: float = 5 * math.pi / 6
    ip_flex_max: float = 17 * math.pi / 18
    belt_arc: pymunk.Circle | None = None


def _link(
    space: pymunk.Space,
    design: GripperDesign,
    protocol: TrialProtocol,
    length_mm: float,
    distal: bool,
    origin: tuple[float, float],
    angle: float,
    friction: float,
    filt: pymunk.ShapeFilter,
) -> tuple[pymunk.Body, list]:
    """A link body with its origin on the proximal joint, x along the link."""
    t = design.link_thickness * _MM
    rho = design.tip_radius * _MM
    depth = protocol.finger_depth * _MM
    dens = protocol.finger_density * _KG * 1e-9  # g/mm^3
    c = length_mm - rho if distal else length_mm
    area = c * t + (math.pi * rho * rho / 2 if distal else 0.0)
    mass = dens * area * depth
    moment = mass * (length_mm**2 + t**2) / 12.0
    body = pymunk.Body(mass, moment)
    body.center_of_gravity = (length_mm / 2, 0.0)
    # Pymunk turns a body about its centre of gravity: set the angle before placing the origin.
    body.angle = angle
    body.position = origin
    if distal and abs(rho - t / 2) > 1e-9:
        shapes = [
            pymunk.Poly(body, [(0, -t / 2), (c, -t / 2), (c, t / 2), (0, t / 2)]),
            pymunk.Circle(body, rho, (c, 0.0)),
        ]
    else:
        shapes = [pymunk.Segment(body, (0.0, 0.0), (c, 0.0), t / 2)]
    for s in shapes:
        s.friction = friction
        s.elasticity = 0.0
        s.filter = filt
    space.add(body, *shapes)
    return body, shapes


def build_hand(space: pymunk.Space, design: GripperDesign, protocol: TrialProtocol, y_palm: float) -> Hand:
    """Add the hand, wide open (theta_M = 0, DPs vertical), to ``space``.

    Parameters
    ----------
    space : pymunk.Space
        The world (mm, g, s).
    design : GripperDesign
        The design (SI).
    protocol : TrialProtocol
        Masses, frictions and belt parameters.
    y_palm : float
        Height of the MP joints above the ground, m.

    Returns
    -------
    Hand
    """
    th = design.theta_ofs
    flex_max = design.theta_M_max
    ip_max = design.theta_I_max
    l_M, l_P, l_D = design.l_M * _MM, design.l_P * _MM, design.l_D * _MM
    t = design.link_thickness * _MM
    rho = design.tip_radius * _MM
    y = y_palm * _MM
    mu = protocol.friction_finger

    palm = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    palm.position = (0.0, y)
    palm_shape = pymunk.Segment(palm, (-l_M / 2, 0.0), (l_M / 2, 0.0), t / 2)
    palm_shape.friction = mu
    palm_shape.filter = _PALM_FILTER
    space.add(palm, palm_shape)

    aP1, aD1 = th - math.pi / 2, -math.pi / 2
    aP2, aD2 = 1.5 * math.pi - th, 1.5 * math.pi
    mp1, mp2 = (l_M / 2, y), (-l_M / 2, y)
    ip1 = (mp1[0] + l_P * math.cos(aP1), y + l_P * math.sin(aP1))
    ip2 = (mp2[0] + l_P * math.cos(aP2), y + l_P * math.sin(aP2))
    pp1, s_pp1 = _link(space, design, protocol, l_P, False, mp1, aP1, mu, _PP1_FILTER)
    dp1, s_dp1 = _link(space, design, protocol, l_D, True, ip1, aD1, mu, _DP1_FILTER)
    pp2, s_pp2 = _link(space, design, protocol, l_P, False, mp2, aP2, mu, _PP2_FILTER)
    dp2, s_dp2 = _link(space, design, protocol, l_D, True, ip2, aD2, mu, _DP2_FILTER)
    s_g = guard_start(design) * _MM
    if math.isfinite(s_g):
        for body in (pp1, pp2):
            guard = pymunk.Segment(body, (s_g, 0.0), (l_P, 0.0), t / 2)
            guard.friction = mu
            guard.elasticity = 0.0
            guard.filter = _GUARD_FILTER
            space.add(guard)

    cons = [
        pymunk.PivotJoint(palm, pp1, (l_M / 2, 0.0), (0.0, 0.0)),
        pymunk.PivotJoint(pp1, dp1, (l_P, 0.0), (0.0, 0.0)),
        pymunk.PivotJoint(palm, pp2, (-l_M / 2, 0.0), (0.0, 0.0)),
        pymunk.PivotJoint(pp2, dp2, (l_P, 0.0), (0.0, 0.0)),
        # MP ranges (0 <= theta_M <= theta_M_max), IP ranges (theta_I <= theta_I_max) and
        # parallel-link stoppers (DP not outwards of vertical).
        pymunk.RotaryLimitJoint(palm, pp1, aP1 - flex_max, aP1),
        pymunk.RotaryLimitJoint(palm, pp2, aP2, aP2 + flex_max),
        pymunk.RotaryLimitJoint(pp1, dp1, -ip_max, _BIG),
        pymunk.RotaryLimitJoint(pp2, dp2, -_BIG, ip_max),
        pymunk.RotaryLimitJoint(palm, dp1, -_BIG, aD1),
        pymunk.RotaryLimitJoint(palm, dp2, aD2, _BIG),
    ]
    bias = (1.0 - protocol.joint_correction) ** (1.0 / protocol.physics_dt)
    for c in cons:
        # The shape filters keep the overlapping neighbours apart; the palm's joints must not switch
        # off the palm's contacts with the PP guards and the DPs.
        c.collide_bodies = c.a is palm
        c.error_bias = bias
    space.add(*cons)

    # The belt body: origin on the DP axis halfway to the tip centre, turning with the DP.
    c_tip = l_D - rho
    s0 = c_tip / 2
    m_b = protocol.belt_mass * _KG
    belt = pymunk.Body(m_b, m_b * (l_D**2 + t**2) / 12.0)
    belt.angle = aD2
    belt.position = (ip2[0] + s0 * math.cos(aD2), ip2[1] + s0 * math.sin(aD2))
    r_face = min(2.0, t / 4)
    # Finger 2's inner side is the local +y side (link direction turned +90 degrees).
    face = pymunk.Segment(
        belt,
        (-s0, t / 2 - r_face + BELT_PROUD * _MM),
        (c_tip - s0, t / 2 - r_face + BELT_PROUD * _MM),
        r_face,
    )
    arc = pymunk.Circle(belt, rho + BELT_PROUD * _MM, (c_tip - s0, 0.0))
    belt_shapes = [face, arc]
    for s in belt_shapes:
        s.friction = protocol.friction_belt
        s.elasticity = 0.0
        s.filter = _DP2_FILTER
    bj = [
        pymunk.GrooveJoint(dp2, belt, (s0 - l_D, 0.0), (s0 + l_D, 0.0), (0.0, 0.0)),
        pymunk.GearJoint(dp2, belt, 0.0, 1.0),
    ]
    if protocol.crawler_blocked:
        bj.append(pymunk.PinJoint(dp2, belt, (0.0, 0.0), (0.0, 0.0)))
    for c in bj:
        c.collide_bodies = False
        c.error_bias = bias
    space.add(belt, *belt_shapes, *bj)

    links = {palm_shape: "palm"}
    for name, shapes in (
        ("PP1", s_pp1),
        ("DP1", s_dp1),
        ("PP2", s_pp2),
        ("DP2", s_dp2),
        ("belt", belt_shapes),
    ):
        for s in shapes:
            links[s] = name
    pivots = [
        (palm, (l_M / 2, 0.0), pp1),
        (pp1, (l_P, 0.0), dp1),
        (palm, (-l_M / 2, 0.0), pp2),
        (pp2, (l_P, 0.0), dp2),
    ]
    return Hand(
        palm,
        pp1,
        dp1,
        pp2,
        dp2,
        belt,
        links,
        pivots,
        s0,
        c_tip,
        (aP1, aD1, aP2, aD2),
        bj,
        flex_max,
        ip_max,
        arc,
    )
