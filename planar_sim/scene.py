"""The Pymunk scene of one trial: ground, object and hand, in mm, g and s (:mod:`planar_sim.units`).

Frictions: Pymunk multiplies the two coefficients of a contact. The object's
shapes carry ``ObjectSpec.friction`` (1.0 by default) and every other surface
its own coefficient from the protocol (belt 1.0, fingers and palm 0.5, ground
0.5) times the material's ratio (:func:`planar_sim.objects.friction_scales`,
exactly 1 for the default material), so the belt-object, finger-object and
ground-object pairs get :func:`planar_sim.objects.contact_frictions`. Hand-ground
contacts get the product of the two surfaces (0.25 for the default material;
not specified; rare with the palm-height feedback).

A sheet (``ObjectSpec.kind == "sheet"``) is a chain of bodies
(:func:`build_sheet_chain`); :attr:`World.body` is its middle segment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import pymunk

from tendon_model.design import GripperDesign
from tendon_model.errors import CrawlergripError
from tendon_model.kinematics import initial_pose, palm_height_for_tip_clearance

from .hand import GROUND_FILTER, OBJECT_FILTER, Hand, build_hand
from .objects import ObjectSpec, friction_scales, sheet_chain
from .protocol import TrialProtocol
from .units import GRAVITY, KG, MM, NEWTON_METRE

__all__ = [
    "World",
    "build_world",
    "build_sheet_chain",
    "start_palm_height",
    "SHEET_FILTER",
    "MAX_SHEET_OMEGA_H",
]

_GROUND_RADIUS = 50.0  # mm: the ground segment's half thickness
_GROUND_HALF_WIDTH = 1e5  # mm


@dataclass
class World:
    """One trial's Pymunk space and handles (Pymunk units).

    Attributes
    ----------
    space : pymunk.Space
    hand : Hand
    body : pymunk.Body
        The object's body (static when ``protocol.static_object``).
    shape : pymunk.Shape
        The object's shape.
    ground : pymunk.Shape or None
    y_palm0 : float
        Palm (MP joint) height at the start, m.
    tip_target : float
        Height below which the palm feedback does not let the lower fingertip go, m.
    bodies : tuple of pymunk.Body
        Every body of the object: ``(body,)`` for a rigid object, a sheet's
        segments left to right (``body`` is the middle one, the sheet's pose).
    shapes : tuple of pymunk.Shape
        Every shape of the object, in the order of ``bodies``.
    """

    space: pymunk.Space
    hand: Hand
    body: pymunk.Body
    shape: pymunk.Shape
    ground: pymunk.Shape | None
    y_palm0: float
    tip_target: float
    bodies: tuple[pymunk.Body, ...] = ()
    shapes: tuple[pymunk.Shape, ...] = ()

    def __post_init__(self) -> None:
        if not self.bodies:
            self.bodies = (self.body,)
        if not self.shapes:
            self.shapes = (self.shape,)


def start_palm_height(design: GripperDesign, obj: ObjectSpec, protocol: TrialProtocol) -> tuple[float, float]:
    """Palm height at the start and the lowest fingertip height the feedback allows, m.

    The hand comes down from above and stops when its lower fingertip is
    ``tip_clearance`` above the ground or its palm (half a link thickness
    below the MP joints) is ``palm_clearance`` above the object, whichever
    comes first. During closing the feedback only keeps the lower tip from
    going below ``tip_clearance`` (the palm never moves down): above a tall
    object the tips start higher and may descend as the MPs flex, wrapping
    below the object's equator instead of being held at their start height.
    """
    q0 = initial_pose(design)
    y_tip = float(palm_height_for_tip_clearance(design, q0, protocol.tip_clearance))
    y_obj = obj.top_height() + protocol.palm_clearance + design.link_thickness / 2
    return max(y_tip, y_obj), protocol.tip_clearance


def build_world(design: GripperDesign, obj: ObjectSpec, protocol: TrialProtocol) -> World:
    """Build the space: ground, the object resting centred under the palm, the open hand.

    Parameters
    ----------
    design : GripperDesign
        The hand (SI).
    obj : ObjectSpec
        The object (SI).
    protocol : TrialProtocol
        Time step, iterations, frictions, validation hooks.

    Returns
    -------
    World
    """
    space = pymunk.Space()
    space.iterations = protocol.iterations
    # Position-error correction per step, not per 1/60 s frame (Pymunk's default): see TrialProtocol.
    space.collision_bias = (1.0 - protocol.contact_correction) ** (1.0 / protocol.physics_dt)
    space.gravity = (0.0, -GRAVITY * MM if protocol.gravity else 0.0)

    ground = None
    if protocol.ground:
        # Thick and wide: an object pushed deep into it is still pushed back out (a thin segment's
        # contact normal flips once the object passes its centre line), and an ejected object
        # flung metres away still lands on ground (the old 5 m half-width let one sink off its end).
        r = _GROUND_RADIUS
        ground = pymunk.Segment(space.static_body, (-_GROUND_HALF_WIDTH, -r), (_GROUND_HALF_WIDTH, -r), r)
        ground.friction = protocol.friction_ground
        ground.filter = GROUND_FILTER
        space.add(ground)

    if obj.kind == "sheet":
        body, shape, bodies, shapes = _build_sheet(space, obj, protocol)
    else:
        body, shape = _build_rigid(space, obj, protocol)
        bodies, shapes = (body,), (shape,)

    y_palm0, tip_target = start_palm_height(design, obj, protocol)
    sb, sf, sg = friction_scales(obj)
    if ground is not None and sg != 1.0:
        ground.friction = protocol.friction_ground * sg
    hand_protocol = protocol
    if sb != 1.0 or sf != 1.0:  # the hand's surfaces carry the material's ratios (objects.contact_frictions)
        hand_protocol = protocol.replace(
            friction_belt=protocol.friction_belt * sb, friction_finger=protocol.friction_finger * sf
        )
    hand = build_hand(space, design, hand_protocol, y_palm0)
    if not math.isfinite(y_palm0):
        raise ValueError("palm start height is not finite")
    return World(space, hand, body, shape, ground, y_palm0, tip_target, bodies, shapes)


def _build_rigid(space: pymunk.Space, obj: ObjectSpec, protocol: TrialProtocol) -> tuple[Any, Any]:
    """The body and shape of a rigid object resting on the ground, added to ``space``."""
    if protocol.static_object:
        body = pymunk.Body(body_type=pymunk.Body.STATIC)
    else:
        m = obj.mass * KG
        if obj.kind == "box":
            moment = pymunk.moment_for_box(m, (obj.width * MM, obj.thickness * MM))
        elif obj.kind == "cyl":
            moment = pymunk.moment_for_circle(m, 0.0, obj.width * MM / 2)
        else:
            moment = pymunk.moment_for_poly(m, [(x * MM, y * MM) for x, y in obj.outline()])
        body = pymunk.Body(m, moment)
    body.position = (protocol.placement_offset * MM, obj.rest_height() * MM)
    if obj.kind == "box":
        shape: pymunk.Shape = pymunk.Poly.create_box(body, (obj.width * MM, obj.thickness * MM))
    elif obj.kind == "cyl":
        shape = pymunk.Circle(body, obj.width * MM / 2)
    else:
        shape = pymunk.Poly(body, [(x * MM, y * MM) for x, y in obj.outline()])
    shape.friction = obj.friction
    shape.elasticity = 0.0
    shape.filter = OBJECT_FILTER
    space.add(body, shape)
    return body, shape


#: Filter of a sheet's segments: like the object's, but segments do not collide with each other.
SHEET_FILTER = pymunk.ShapeFilter(
    categories=OBJECT_FILTER.categories, mask=OBJECT_FILTER.mask & ~OBJECT_FILTER.categories
)

#: Largest omega * h of a sheet chain's fastest mode at the trial's Pymunk step h.
MAX_SHEET_OMEGA_H: float = 1.6


def build_sheet_chain(
    space: pymunk.Space,
    obj: ObjectSpec,
    protocol: TrialProtocol,
    x0: float = 0.0,
    y0: float | None = None,
    static: bool = False,
) -> tuple[list[pymunk.Body], list[pymunk.Shape]]:
    """Add a sheet lying flat to ``space``: its segments, pivots, rotary springs and dampers.

    The chain is :func:`planar_sim.objects.sheet_chain`: segment ``i``'s box
    (``segment_length`` x thickness) joined to segment ``i+1`` by a pivot at
    their common end on the mid-plane (its position error corrected by
    ``protocol.joint_correction`` per step, as the hand's joints), a
    ``DampedRotarySpring`` (rest angle 0, ``joint_stiffness``,
    ``joint_damping``). Segments do not collide with each other.

    Parameters
    ----------
    space : pymunk.Space
        The space (Pymunk units: mm, g, s).
    obj : ObjectSpec
        A sheet (SI).
    protocol : TrialProtocol
        Its ``physics_dt`` and ``joint_correction``.
    x0 : float
        x of the sheet's middle, m.
    y0 : float, optional
        y of its mid-plane, m (default: resting on the ground, ``thickness / 2``).
    static : bool
        Every segment a static body (the validation hook ``static_object``).

    Returns
    -------
    (list of pymunk.Body, list of pymunk.Shape)
        Left to right.

    Raises
    ------
    CrawlergripError
        The chain is too stiff for the step: its fastest mode has ``omega * h``
        above :data:`MAX_SHEET_OMEGA_H` (Chipmunk's rotary spring is explicit and
        would ring); the message says which segment count would do, or that the
        sheet is stiff enough to be a ``box``.
    """
    ch = sheet_chain(obj)
    h = protocol.physics_dt
    if ch.omega_max * h > MAX_SHEET_OMEGA_H and not static:
        fewer = [n for n in range(3, obj.segments, 2) if _chain_omega(obj, n) * h <= MAX_SHEET_OMEGA_H]
        hint = (
            f"use {fewer[-1]} segments or fewer (sheet:LxT/{fewer[-1]})"
            if fewer
            else f"it is stiff enough to be a rigid box (box:{obj.width * 1e3:.6g}x{obj.thickness * 1e3:.6g})"
        )
        raise CrawlergripError(
            f"sheet {obj.name} with {obj.segments} segments is too stiff for the time step: its fastest "
            f"joint mode has omega*h = {ch.omega_max * h:.3g} > {MAX_SHEET_OMEGA_H:g}; {hint}"
        )
    ell = ch.segment_length * MM
    t = obj.thickness * MM
    y = (obj.thickness / 2 if y0 is None else y0) * MM
    bias = (1.0 - protocol.joint_correction) ** (1.0 / h)
    k = ch.joint_stiffness * NEWTON_METRE
    c = ch.joint_damping * NEWTON_METRE
    m = ch.segment_mass * KG
    moment = pymunk.moment_for_box(m, (ell, t))
    bodies: list[pymunk.Body] = []
    shapes: list[pymunk.Shape] = []
    for xc in ch.centres(x0):
        b = pymunk.Body(body_type=pymunk.Body.STATIC) if static else pymunk.Body(m, moment)
        b.position = (xc * MM, y)
        sh = pymunk.Poly.create_box(b, (ell, t))
        sh.friction = obj.friction
        sh.elasticity = 0.0
        sh.filter = SHEET_FILTER
        space.add(b, sh)
        bodies.append(b)
        shapes.append(sh)
    if not static:
        for a, b in zip(bodies, bodies[1:], strict=False):
            pj = pymunk.PivotJoint(a, b, (ell / 2, 0.0), (-ell / 2, 0.0))
            pj.collide_bodies = False
            pj.error_bias = bias
            sp = pymunk.DampedRotarySpring(a, b, 0.0, k, c)
            sp.collide_bodies = False
            space.add(pj, sp)
    return bodies, shapes


def _chain_omega(obj: ObjectSpec, n: int) -> float:
    return sheet_chain(obj.with_(segments=n)).omega_max


def _build_sheet(
    space: pymunk.Space, obj: ObjectSpec, protocol: TrialProtocol
) -> tuple[Any, Any, tuple[Any, ...], tuple[Any, ...]]:
    """A sheet resting on the ground; its pose body and shape are the middle segment's."""
    bodies, shapes = build_sheet_chain(
        space, obj, protocol, protocol.placement_offset, static=protocol.static_object
    )
    mid = len(bodies) // 2
    return bodies[mid], shapes[mid], tuple(bodies), tuple(shapes)
