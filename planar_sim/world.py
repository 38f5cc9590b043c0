"""The Pymunk world of one trial: ground, object and hand, in mm, g and s.

Pymunk works in millimetres, grams and seconds (SPEC: in metres the default
collision slop of 0.1 lets a resting 10 mm box sink 2 mm; in mm it sinks
0.1 mm). The public API stays in SI; the factors below convert:
1 m = 1e3 mm, 1 kg = 1e3 g, 1 N = 1e6 g mm/s^2, 1 N m = 1e9 g mm^2/s^2.

Frictions: Pymunk multiplies the two coefficients of a contact. The object's
shapes carry ``ObjectSpec.friction`` (1.0 by default) and every other surface
its own coefficient from the protocol (belt 1.0, fingers and palm 0.5, ground
0.5), so the belt-object, finger-object and ground-object pairs get exactly
those values. Hand-ground contacts get 0.25 (not specified; rare with the
palm-height feedback).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pymunk

from tendon_model.design import GripperDesign
from tendon_model.kinematics import initial_pose, palm_height_for_tip_clearance

from .hand import GROUND_FILTER, OBJECT_FILTER, Hand, build_hand
from .objects import ObjectSpec
from .protocol import TrialProtocol

__all__ = ["World", "build_world", "MM", "KG", "NEWTON", "NEWTON_METRE", "GRAVITY"]

MM: float = 1e3
"""mm per m."""
KG: float = 1e3
"""g per kg."""
NEWTON: float = 1e6
"""g mm/s^2 per N."""
NEWTON_METRE: float = 1e9
"""g mm^2/s^2 per N m."""
GRAVITY: float = 9.81
"""m/s^2."""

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
    """

    space: pymunk.Space
    hand: Hand
    body: pymunk.Body
    shape: pymunk.Shape
    ground: pymunk.Shape | None
    y_palm0: float
    tip_target: float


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

    y_palm0, tip_target = start_palm_height(design, obj, protocol)
    hand = build_hand(space, design, protocol, y_palm0)
    if not math.isfinite(y_palm0):
        raise ValueError("palm start height is not finite")
    return World(space, hand, body, shape, ground, y_palm0, tip_target)
