"""The trial's world as a MuJoCo model: the same hand, object and ground as planar MJCF text.

This module writes text only and needs no ``mujoco`` package; the engine that
loads and steps the model is :class:`planar_sim.mujoco_world.MujocoEngine`
(which re-exports every name here).

The model (:func:`mjcf`) is generated from the design, in SI units, in MuJoCo's
x-z plane (x to the right, z up; the project's y is MuJoCo's z, and a hinge
about -y turns counter-clockwise as seen in every figure of the project):

- the palm: a body on a vertical slide joint, driven at the commanded speed (its
  height and speed are set before every MuJoCo step, so the hand's reactions do
  not move it, as Pymunk's kinematic palm);
- each finger a kinematic chain palm -> PP -> DP of hinge joints whose
  coordinates are the project's joint angles (``theta_M`` from 0, ``theta_I``
  from ``theta_ofs`` via the hinge's reference angle), with the mechanism's
  ranges as joint limits (``0 <= theta_M <= theta_M_max``,
  ``theta_I <= theta_I_max``) and the parallel-link stopper as the lower limit
  of a fixed tendon ``theta_M + theta_I >= theta_ofs``;
- the crawler belt: a body on a slide joint along finger 2's DP, carrying the
  belt's contact surfaces (the inner face and the tip arc, ``BELT_PROUD`` proud
  of the DP). Its slide speed is the belt's surface speed, so the object's
  friction on the belt enters MuJoCo's solve; the trial puts it back at its
  nominal place after every step and adds the slide to ``theta_c``, as with
  Pymunk's belt body. Round the tip the belt runs along the arc: the arc is a
  disc turning about the tip-arc centre (body ``belt_tip``), its angle tied to
  the slide by an equality constraint (angle = slide / arc radius), so its
  surface moves at the belt's speed along the arc and a normal force on the arc,
  which passes through the centre, drives nothing. (Pymunk's default moves the
  arc with the belt body along the DP axis, so there a normal force on the arc
  pushes the belt by its component along the DP; Pymunk's opt-in
  ``belt_tip_tangential`` is its approximation of what this disc does. MuJoCo
  always runs the belt round the tip, and takes that option as already met.)
- the object: a body on two slide joints and a hinge (it moves in the plane
  only), a box, a sphere for a cylinder (its section in the plane is the disc)
  or a convex prism for a polygon; its mass and moment of inertia are the
  planar object's;
- link shapes with the same sections as Pymunk's: a link is a capsule of
  diameter ``link_thickness`` along its axis (a DP with another tip radius a box
  and a sphere), so every contact lies in the plane.

Contacts: only the pairs the hardware has, listed one by one (MuJoCo's
``<contact><pair>``), each with its own friction coefficient as the product
of the two surfaces' coefficients, as in Pymunk (:mod:`planar_sim.world`): the
object against every hand part and the ground, the hand against the ground,
the two fingers against each other, the palm against the DPs and the belt, and
a PP's palm guard against the palm (:func:`planar_sim.hand.guard_start`).

Masses and inertias are those of :mod:`planar_sim.hand`: links of
``finger_density`` over their area times ``finger_depth``, the belt's
``belt_mass``, and the object's own mass and moment of inertia.
"""

from __future__ import annotations

import math
from typing import Any
from xml.sax.saxutils import quoteattr

from tendon_model.design import GripperDesign

from .crawler import BELT_PROUD
from .engine import MujocoSettings
from .hand import guard_start
from .objects import ObjectSpec, contact_frictions, sheet_chain
from .protocol import TrialProtocol
from .world import start_palm_height

__all__ = ["mjcf", "clamped_sheet_mjcf", "object_moment"]

_BIG = 10.0  # rad: an effectively open side of a joint range
#: Mass of the belt's tip disc, kg. Its moment of inertia is a uniform disc's of the arc's radius,
#: so along the belt's path it adds half its mass, 0.05 g, 1% of the 5 g belt; DP2 carries the 0.1 g.
_TIP_MASS = 1e-4


def object_moment(obj: ObjectSpec) -> float:
    """The object's moment of inertia about its centre (the body origin) in the plane, kg m^2.

    A box ``m*(w^2 + t^2)/12``, a disc ``m*r^2/2``, a polygon the moment of its
    uniform area about the origin (the same formulas Pymunk's ``moment_for_*`` use).
    """
    m = obj.mass
    if obj.kind == "box":
        return m * (obj.width**2 + obj.thickness**2) / 12.0
    if obj.kind == "cyl":
        return m * (obj.width / 2) ** 2 / 2.0
    vs = obj.outline()
    num = den = 0.0
    for (x0, y0), (x1, y1) in zip(vs, vs[1:] + vs[:1], strict=True):
        c = x0 * y1 - x1 * y0
        num += c * (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1)
        den += c
    return m * num / (6.0 * den)


def _f(v: float) -> str:
    return repr(float(v))


def _v(*vs: float) -> str:
    return " ".join(_f(v) for v in vs)


def _inertial(mass: float, com_x: float, lx: float, ly: float, lz: float) -> str:
    """An inertial element of a uniform box (sizes lx, ly, lz, m) with its centre at (com_x, 0, 0)."""
    ixx = mass * (ly * ly + lz * lz) / 12.0
    iyy = mass * (lx * lx + lz * lz) / 12.0
    izz = mass * (lx * lx + ly * ly) / 12.0
    return f'<inertial pos="{_v(com_x, 0, 0)}" mass="{_f(mass)}" diaginertia="{_v(ixx, iyy, izz)}"/>'


def _link_geoms(name: str, length: float, distal: bool, t: float, rho: float) -> tuple[list[str], list[str]]:
    """Geoms of a link along its local x (capsule, or box + sphere tip), and their names."""
    if distal and abs(rho - t / 2) > 1e-12:
        c = length - rho
        return [
            f'<geom name="{name}" type="box" pos="{_v(c / 2, 0, 0)}" size="{_v(c / 2, 0.015, t / 2)}"/>',
            f'<geom name="{name}_tip" type="sphere" pos="{_v(c, 0, 0)}" size="{_f(rho)}"/>',
        ], [name, f"{name}_tip"]
    c = length - rho if distal else length
    geom = f'<geom name="{name}" type="capsule" fromto="{_v(0, 0, 0, c, 0, 0)}" size="{_f(t / 2)}"/>'
    return [geom], [name]


def _sheet_bodies(obj: ObjectSpec, P: TrialProtocol, add: Any, clamped: bool = False) -> list[str]:
    """A sheet as a tree of segment bodies rooted at its middle one (``object``); returns its geoms.

    The chain of :func:`planar_sim.objects.sheet_chain`: segments of ``segment_length`` x
    thickness, neighbours joined on the mid-plane by a hinge with the chain's rotary spring
    (``stiffness``, rest angle 0) and damper (``damping``, which MuJoCo's Euler integrator
    treats implicitly). The middle segment carries the sheet's planar joints and is its pose,
    as in Pymunk; segments do not touch each other.
    """
    ch = sheet_chain(obj)
    n, ls = ch.segments, ch.segment_length
    mid = n // 2
    half = _v(ls / 2, obj.depth / 2, obj.thickness / 2)
    ixx = ch.segment_mass * (obj.depth**2 + obj.thickness**2) / 12.0
    izz = ch.segment_mass * (ls**2 + obj.depth**2) / 12.0
    diag = _v(ixx, ch.segment_moment, izz)
    inertial = f'<inertial pos="0 0 0" mass="{_f(ch.segment_mass)}" diaginertia="{diag}"/>'
    hinge = (
        f'type="hinge" axis="0 -1 0" stiffness="{_f(ch.joint_stiffness)}" damping="{_f(ch.joint_damping)}"'
    )
    static = P.static_object
    names = []
    add(f'<body name="object" pos="{_v(P.placement_offset, 0, obj.thickness / 2)}">')
    if not static and not clamped:
        add('<joint name="obj_x" type="slide" axis="1 0 0"/>')
        add('<joint name="obj_z" type="slide" axis="0 0 1"/>')
        add('<joint name="obj_rot" type="hinge" axis="0 -1 0"/>')
        add(inertial)
    add(f'<geom name="object" type="box" size="{half}"/>')
    names.append("object")
    for side, sign in (("r", 1.0), ("l", -1.0)):
        count = n - 1 - mid if sign > 0 else mid
        for k in range(1, count + 1):
            # Each child sits one segment further out; its hinge is at the common end.
            add(f'<body name="seg_{side}{k}" pos="{_v(sign * ls, 0, 0)}">')
            if not static:
                add(f'<joint name="sheet_{side}{k}" pos="{_v(-sign * ls / 2, 0, 0)}" {hinge}/>')
                add(inertial)
            add(f'<geom name="seg_{side}{k}" type="box" size="{half}"/>')
            names.append(f"seg_{side}{k}")
        add("</body>" * count)
    add("</body>")
    return names


def clamped_sheet_mjcf(obj: ObjectSpec, gravity: float = 9.81, settings: MujocoSettings | None = None) -> str:
    """A sheet alone, its middle segment clamped at its centre: two cantilevers of length ``L/2``.

    For checking the MuJoCo chain against Euler-Bernoulli
    (:func:`planar_sim.objects.cantilever_tip_deflection`); the segments are the trial's, and
    the model has no ground and no hand. The outermost right segment is ``seg_r{n//2}``.

    Parameters
    ----------
    obj : ObjectSpec
        A sheet.
    gravity : float
        m/s^2 (downwards).
    settings : MujocoSettings, optional
        The step (``protocol.dt / substeps``) and solver.
    """
    S = settings if settings is not None else MujocoSettings()
    P = TrialProtocol()
    lines: list[str] = []
    _sheet_bodies(obj, P, lines.append, clamped=True)
    head = [
        '<mujoco model="clamped sheet">',
        '<compiler angle="radian" autolimits="true"/>',
        f'<option timestep="{_f(P.dt / S.substeps)}" gravity="{_v(0, 0, -gravity)}" integrator="Euler"/>',
        '<default><geom contype="0" conaffinity="0"/></default>',
        "<worldbody>",
    ]
    return "\n".join([*head, *lines, "</worldbody>", "</mujoco>"]) + "\n"


def mjcf(
    design: GripperDesign,
    obj: ObjectSpec | None,
    protocol: TrialProtocol | None = None,
    settings: MujocoSettings | None = None,
) -> str:
    """The MJCF text of one trial's world: the open hand over the ground, the object resting under it.

    Parameters
    ----------
    design : GripperDesign
        The hand (SI).
    obj : ObjectSpec or None
        The object, placed resting centred under the palm (offset by
        ``protocol.placement_offset``); None for the hand alone (over the ground, palm at
        the height it would have over a flat object).
    protocol : TrialProtocol, optional
        Masses, frictions, time step, gravity and ground (default ``TrialProtocol()``).
    settings : MujocoSettings, optional
        MuJoCo's solver settings (default ``MujocoSettings()``).

    Returns
    -------
    str
        A complete ``<mujoco>`` document; ``mujoco.MjModel.from_xml_string`` loads it. Joint
        names: ``palm_z``, ``MP1``, ``IP1``, ``MP2``, ``IP2``, ``belt`` (absent when the
        crawler is blocked), ``obj_x``, ``obj_z``, ``obj_rot`` (absent for a static object);
        tendons ``stopper1``/``stopper2`` are the parallel-link stoppers.
    """
    P = protocol if protocol is not None else TrialProtocol()
    S = settings if settings is not None else MujocoSettings()
    th = design.theta_ofs
    l_M, l_P, l_D = design.l_M, design.l_P, design.l_D
    t = design.link_thickness
    rho = design.tip_radius
    depth = P.finger_depth
    dens = P.finger_density
    placed = obj if obj is not None else ObjectSpec("box", 0.05, 0.01)
    y_palm0, _ = start_palm_height(design, placed, P)

    def link_mass(length: float, distal: bool) -> float:
        c = length - rho if distal else length
        area = c * t + (math.pi * rho * rho / 2 if distal else 0.0)
        return dens * area * depth

    aP1, aD1 = th - math.pi / 2, -math.pi / 2
    aP2, aD2 = 1.5 * math.pi - th, 1.5 * math.pi
    mp_max, ip_max = design.theta_M_max, design.theta_I_max
    mu_b, mu_f, mu_g = P.friction_belt, P.friction_finger, P.friction_ground
    ts = P.dt / S.substeps
    c_tip = l_D - rho
    s0 = c_tip / 2
    proud = BELT_PROUD
    r_face = min(2.0e-3, t / 4)
    r_arc = rho + proud
    i_tip = _TIP_MASS * r_arc * r_arc / 2
    s_g = guard_start(design)

    parts: dict[str, list[str]] = {}
    lines: list[str] = []
    add = lines.append

    def finger(i: int, x_mp: float, a_p: float, a_d: float, axis: str) -> None:
        add(f'<body name="pp{i}" pos="{_v(x_mp, 0, 0)}" axisangle="0 -1 0 {_f(a_p)}">')
        add(f'<joint name="MP{i}" type="hinge" axis="{axis}" range="{_v(0.0, mp_max)}"/>')
        add(_inertial(link_mass(l_P, False), l_P / 2, l_P, depth, t))
        g, names = _link_geoms(f"PP{i}", l_P, False, t, rho)
        lines.extend(g)
        parts[f"PP{i}"] = names
        if math.isfinite(s_g):
            ends = _v(s_g, 0, 0, l_P, 0, 0)
            add(f'<geom name="guard{i}" type="capsule" fromto="{ends}" size="{_f(t / 2)}"/>')
        add(f'<body name="dp{i}" pos="{_v(l_P, 0, 0)}" axisangle="0 -1 0 {_f(a_d - a_p)}">')
        add(f'<joint name="IP{i}" type="hinge" axis="{axis}" ref="{_f(th)}" range="{_v(-_BIG, ip_max)}"/>')
        add(_inertial(link_mass(l_D, True), l_D / 2, l_D, depth, t))
        g, names = _link_geoms(f"DP{i}", l_D, True, t, rho)
        lines.extend(g)
        parts[f"DP{i}"] = names
        if i == 2:
            m_b = P.belt_mass
            add(f'<body name="belt" pos="{_v(s0, 0, 0)}">')
            if not P.crawler_blocked:
                add('<joint name="belt" type="slide" axis="1 0 0"/>')
            add(_inertial(m_b, 0.0, l_D, depth, t))
            z_face = t / 2 - r_face + proud
            add(
                f'<geom name="belt_face" type="capsule" fromto="{_v(-s0, 0, z_face, c_tip - s0, 0, z_face)}" '
                f'size="{_f(r_face)}"/>'
            )
            if P.crawler_blocked:
                add(f'<geom name="belt_arc" type="sphere" pos="{_v(c_tip - s0, 0, 0)}" size="{_f(r_arc)}"/>')
            add("</body>")
            if not P.crawler_blocked:
                # The belt round the tip: a disc turning about the tip-arc centre, its angle tied to
                # the belt's slide (equality below), so that its surface moves along the arc at the
                # belt's speed. A normal force passes through the centre and drives nothing; only
                # the friction along the arc drives the belt.
                add(f'<body name="belt_tip" pos="{_v(c_tip, 0, 0)}">')
                add('<joint name="belt_tip" type="hinge" axis="0 1 0"/>')
                add(
                    f'<inertial pos="0 0 0" mass="{_f(_TIP_MASS)}" '
                    f'diaginertia="{_v(i_tip / 2, i_tip, i_tip / 2)}"/>'
                )
                add(f'<geom name="belt_arc" type="sphere" size="{_f(r_arc)}"/>')
                add("</body>")
            parts["belt"] = ["belt_face", "belt_arc"]
        add("</body>")
        add("</body>")

    add(f'<body name="palm" pos="{_v(0, 0, y_palm0)}" gravcomp="1">')
    add('<joint name="palm_z" type="slide" axis="0 0 1"/>')
    add(_inertial(S.palm_mass, 0.0, l_M, depth, t))
    add(f'<geom name="palm" type="capsule" fromto="{_v(-l_M / 2, 0, 0, l_M / 2, 0, 0)}" size="{_f(t / 2)}"/>')
    parts["palm"] = ["palm"]
    finger(1, l_M / 2, aP1, aD1, "0 1 0")
    finger(2, -l_M / 2, aP2, aD2, "0 -1 0")
    add("</body>")

    obj_geoms = ["object"]
    if obj is not None and obj.kind == "sheet":
        obj_geoms = _sheet_bodies(obj, P, add)
    elif obj is not None:
        x0 = P.placement_offset
        add(f'<body name="object" pos="{_v(x0, 0, obj.rest_height())}">')
        if not P.static_object:
            add('<joint name="obj_x" type="slide" axis="1 0 0"/>')
            add('<joint name="obj_z" type="slide" axis="0 0 1"/>')
            add('<joint name="obj_rot" type="hinge" axis="0 -1 0"/>')
            m = obj.mass
            i_y = object_moment(obj)
            # The planar moment is about y; the other two only need to make a valid inertia.
            add(f'<inertial pos="0 0 0" mass="{_f(m)}" diaginertia="{_v(i_y, i_y, i_y)}"/>')
        if obj.kind == "box":
            half = _v(obj.width / 2, obj.depth / 2, obj.thickness / 2)
            add(f'<geom name="object" type="box" size="{half}"/>')
        elif obj.kind == "cyl":
            add(f'<geom name="object" type="sphere" size="{_f(obj.width / 2)}"/>')
        else:
            add('<geom name="object" type="mesh" mesh="object"/>')
        add("</body>")

    # Contact pairs, each with its friction (the product of the two surfaces' coefficients).
    mu_part = {name: (mu_b if name == "belt" else mu_f) for name in parts}
    pairs: list[tuple[str, str, float]] = []
    if obj is not None:
        # The object's pairs as in Pymunk, its material included (objects.contact_frictions).
        mu_obj = contact_frictions(obj, P)
        for og in obj_geoms:
            for name, geoms in parts.items():
                pairs += [(g, og, mu_obj["belt" if name == "belt" else "finger"]) for g in geoms]
            if P.ground:
                pairs.append((og, "ground", mu_obj["ground"]))
    if P.ground:
        for name, geoms in parts.items():
            pairs += [(g, "ground", mu_part[name] * mu_g) for g in geoms]
    for a in ("PP1", "DP1"):
        for b in ("PP2", "DP2", "belt"):
            pairs += [(ga, gb, mu_part[a] * mu_part[b]) for ga in parts[a] for gb in parts[b]]
    for b in ("DP1", "DP2", "belt"):
        pairs += [("palm", gb, mu_f * mu_part[b]) for gb in parts[b]]
    if math.isfinite(s_g):
        pairs += [("guard1", "palm", mu_f * mu_f), ("guard2", "palm", mu_f * mu_f)]

    solref = _v(max(S.contact_timeconst, 2 * ts), S.contact_dampratio)
    solref_lim = _v(max(S.limit_timeconst, 2 * ts), 1.0)
    solimp = _v(*S.solimp)
    g = -9.81 if P.gravity else 0.0
    head = [
        '<mujoco model="crawlergrip">',
        '<compiler angle="radian" autolimits="true"/>',
        f'<option timestep="{_f(ts)}" gravity="{_v(0, 0, g)}" iterations="{S.iterations}" '
        f'ls_iterations="{S.ls_iterations}" tolerance="{_f(S.tolerance)}" cone="{S.cone}" '
        f'impratio="{_f(S.impratio)}" noslip_iterations="{S.noslip_iterations}" integrator="Euler"/>',
        '<size memory="4M"/>',
        "<default>",
        f'<geom contype="0" conaffinity="0" condim="3" solref="{solref}" solimp="{solimp}"/>',
        f'<joint solreflimit="{solref_lim}" solimplimit="{solimp}"/>',
        f'<tendon solreflimit="{solref_lim}" solimplimit="{solimp}"/>',
        "</default>",
    ]
    if obj is not None and obj.kind not in ("box", "cyl"):
        verts = []
        for x, y in obj.outline():
            verts += [x, -obj.depth / 2, y, x, obj.depth / 2, y]
        head += ["<asset>", f'<mesh name="object" vertex="{_v(*verts)}"/>', "</asset>"]
    head.append("<worldbody>")
    if P.ground:
        head.append('<geom name="ground" type="plane" size="100 100 0.1"/>')
    tail = ["</worldbody>", "<tendon>"]
    for i in (1, 2):
        tail.append(f'<fixed name="stopper{i}" range="{_v(th, _BIG)}">')
        tail.append(f'<joint joint="MP{i}" coef="1"/><joint joint="IP{i}" coef="1"/>')
        tail.append("</fixed>")
    tail.append("</tendon>")
    if not P.crawler_blocked:
        # Belt surface speed on the arc = its slide speed: angle = slide / r_arc (turning about the
        # DP's +y, the surface on the inner face moves towards the IP as the slide decreases).
        tail.append("<equality>")
        tail.append(
            f'<joint name="belt_round_tip" joint1="belt_tip" joint2="belt" '
            f'polycoef="{_v(0, 1 / r_arc, 0, 0, 0)}" solref="{solref_lim}" solimp="{solimp}"/>'
        )
        tail.append("</equality>")
    tail.append("<contact>")
    for g1, g2, mu in pairs:
        tail.append(
            f'<pair geom1={quoteattr(g1)} geom2={quoteattr(g2)} condim="3" '
            f'friction="{_v(mu, mu, 0.005, 0.0001, 0.0001)}" solref="{solref}" solimp="{solimp}"/>'
        )
    tail.append("</contact>")
    tail.append("</mujoco>")
    return "\n".join(head + lines + tail) + "\n"
