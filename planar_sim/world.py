"""The Pymunk world of one trial: ground, object and hand, in mm, g and s.

Pymunk works in millimetres, grams and seconds (SPEC: in metres the default
collision slop of 0.1 lets a resting 10 mm box sink 2 mm; in mm it sinks
0.1 mm). The public API stays in SI; the factors below convert:
1 m = 1e3 mm, 1 kg = 1e3 g, 1 N = 1e6 g mm/s^2, 1 N m = 1e9 g mm^2/s^2.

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

import functools
import math
from array import array
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import pymunk
from pymunk._chipmunk_cffi import ffi as _ffi
from pymunk._chipmunk_cffi import lib as _cp

from tendon_model.design import GripperDesign
from tendon_model.errors import CrawlergripError
from tendon_model.kinematics import initial_pose, palm_height_for_tip_clearance

from .engine import Engine
from .hand import GROUND_FILTER, OBJECT_FILTER, Hand, build_hand
from .objects import ObjectSpec, friction_scales, sheet_chain
from .protocol import TrialProtocol

__all__ = [
    "World",
    "build_world",
    "BodyBatch",
    "PymunkEngine",
    "tip_surface_velocity",
    "MM",
    "KG",
    "NEWTON",
    "NEWTON_METRE",
    "GRAVITY",
]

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


#: The per-body values :class:`BodyBatch` reads, and the loads it writes.
STATE_FIELDS: tuple[str, ...] = ("angle", "x", "y", "vx", "vy", "w")
LOAD_FIELDS: tuple[str, ...] = ("fx", "fy", "torque")

_NATIVE = all(
    hasattr(_cp, n)
    for n in (
        "cpSpaceEachBody",
        "pmSpaceBodyGetIteratorFuncBatched",
        "pmSpaceBodySetIteratorFuncBatched",
        "pmFloatArrayNew",
        "pmFloatArrayFree",
        "pmIntArrayNew",
        "pmIntArrayFree",
        "BODY_ID",
        "ANGLE",
        "POSITION",
        "VELOCITY",
        "ANGULAR_VELOCITY",
        "FORCE",
        "TORQUE",
    )
)


def _user_data(body: pymunk.Body) -> int:
    return int(_ffi.cast("uintptr_t", _cp.cpBodyGetUserData(body._body)))


def _batched(n_float: int, n_int: int, fields: int) -> tuple[Any, Any, Any]:
    """A ``pmBatchedData`` with its own float and int arrays (freed with it), fixed sizes."""
    f_arr = _ffi.gc(_cp.pmFloatArrayNew(n_float), _cp.pmFloatArrayFree)
    i_arr = _ffi.gc(_cp.pmIntArrayNew(n_int), _cp.pmIntArrayFree)
    data = _ffi.new("pmBatchedData *")
    data.fields = fields
    data.floatArray = f_arr
    data.intArray = i_arr
    return data, f_arr, i_arr


@functools.cache
def _native_layout() -> tuple[tuple[int, ...], tuple[int, ...]] | None:
    """Where Pymunk's batch iterators put each value of one body's record, found by trying them.

    The packing order is Pymunk's own (its batch module is marked experimental, and the order
    of the position and the angle is not the same in every release), so it is probed on a
    scratch body with distinct values rather than assumed. Returns the offsets of
    :data:`STATE_FIELDS` in a read record and of :data:`LOAD_FIELDS` in a written one, or None
    if the iterators do not behave as expected.
    """
    if not _NATIVE:
        return None
    try:
        return _probe()
    except _ffi.error:  # a Pymunk whose batch structures differ
        return None


def _probe() -> tuple[tuple[int, ...], tuple[int, ...]] | None:
    space = pymunk.Space()
    body = pymunk.Body(1.0, 1.0)
    space.add(body)
    values = {"angle": 3.0, "x": 1.0, "y": 2.0, "vx": 4.0, "vy": 5.0, "w": 6.0}
    body.position = (values["x"], values["y"])
    body.angle = values["angle"]
    body.velocity = (values["vx"], values["vy"])
    body.angular_velocity = values["w"]
    fields = _cp.ANGLE | _cp.POSITION | _cp.VELOCITY | _cp.ANGULAR_VELOCITY
    data, f_arr, _ = _batched(16, 4, fields)
    _cp.cpSpaceEachBody(space._space, _ffi.addressof(_cp, "pmSpaceBodyGetIteratorFuncBatched"), data)
    got = [f_arr.arr[i] for i in range(f_arr.num)]
    if sorted(got) != sorted(values.values()):
        return None
    state = tuple(got.index(values[name]) for name in STATE_FIELDS)
    data, f_arr, _ = _batched(16, 4, _cp.FORCE | _cp.TORQUE)
    for i, v in enumerate((7.0, 8.0, 9.0)):
        f_arr.arr[i] = v
    _cp.cpSpaceEachBody(space._space, _ffi.addressof(_cp, "pmSpaceBodySetIteratorFuncBatched"), data)
    f, t = _cp.cpBodyGetForce(body._body), _cp.cpBodyGetTorque(body._body)
    load = tuple(int(v) - 7 for v in (f.x, f.y, t))
    if sorted(load) != [0, 1, 2] or f_arr.num != 3:
        return None
    return state, load


class BodyBatch:
    """The state of every body of one space read, and every body's force and torque set, in one call.

    A trial reads the angles, positions and velocities of its bodies and sets the
    forces and torques of most of them every step; through Pymunk's properties each
    of these is a Python call and a conversion. A batch does each direction in one
    Chipmunk call over all the space's bodies (Pymunk's batch iterators,
    ``pymunk.batch``, called directly with their buffers kept), calling the same
    Chipmunk accessors the properties call (``cpBodyGetAngle``, ``cpBodySetForce``,
    ...), so the values are the same doubles and the writes have the same effects
    (a force or torque set wakes the body).

    Usage::

        batch = BodyBatch(space, bodies)
        i = batch.state_index(body, "angle")    # into batch.state, once
        j = batch.load_index(body, "torque")    # into batch.load, once
        batch.read();  a = batch.state[i]       # after each step
        batch.load[j] = t;  batch.write()       # before each step

    In a hot loop call ``each(c_space, fn, data)`` after ``arr.num = 0`` with the
    attributes ``each``, ``c_space`` and ``get_fn``/``get_data``/``get_arr`` (read)
    or ``set_fn``/``set_data``/``set_arr`` (write), which is what :meth:`read` and
    :meth:`write` do.

    Every body of the space is written: :attr:`load` starts at zero, the value
    Chipmunk resets a dynamic body's force and torque to after each step, so a body
    whose slots are never set is not pushed (a force set on it before the first
    write is cleared); a kinematic or static body's force is never used by Chipmunk.
    The space must not gain or lose bodies while the batch is used (the buffers are
    sized for its bodies at construction).

    Parameters
    ----------
    space : pymunk.Space
        The space; all its bodies (those of ``space.bodies`` and its static body)
        are read and written, in Chipmunk's order.
    bodies : sequence of pymunk.Body
        The bodies whose slots will be asked for (each must be in ``space``).
    native : bool, optional
        Use Pymunk's batch iterators (default: when this Pymunk has them and they pack
        their records as probed on a scratch body); False
        reads and writes body by body through the same C accessors (same values,
        slower), for an old Pymunk and for tests.

    Attributes
    ----------
    state : memoryview or array.array of float
        After :meth:`read`: per body the angle (rad), position (mm), velocity (mm/s)
        and angular velocity (rad/s), at the indices :meth:`state_index` gives.
    load : memoryview or array.array of float
        Per body the force (g mm/s^2) and torque (g mm^2/s^2) :meth:`write` sets, at
        the indices :meth:`load_index` gives.
    """

    def __init__(
        self, space: pymunk.Space, bodies: Sequence[pymunk.Body], native: bool | None = None
    ) -> None:
        layout = _native_layout() if native is None or native else None
        self.native = layout is not None
        self.c_space = space._space
        self.each: Callable[..., None]
        if layout is not None:
            state_off, load_off = layout
            ids_data, _, i_arr = _batched(4, 64, _cp.BODY_ID)
            _cp.cpSpaceEachBody(
                self.c_space, _ffi.addressof(_cp, "pmSpaceBodyGetIteratorFuncBatched"), ids_data
            )
            order = [int(i_arr.arr[i]) for i in range(i_arr.num)]
            n = len(order)
            n_s, n_l = len(STATE_FIELDS), len(LOAD_FIELDS)
            # Sizes with room to spare: Pymunk's push grows an array when it is within two of full,
            # which would move the memory under the views below.
            fields = _cp.ANGLE | _cp.POSITION | _cp.VELOCITY | _cp.ANGULAR_VELOCITY
            self.get_data, self.get_arr, _ = _batched(n * n_s + 4, 4, fields)
            self.set_data, self.set_arr, _ = _batched(n * n_l + 4, 4, _cp.FORCE | _cp.TORQUE)
            self.get_fn = _ffi.addressof(_cp, "pmSpaceBodyGetIteratorFuncBatched")
            self.set_fn = _ffi.addressof(_cp, "pmSpaceBodySetIteratorFuncBatched")
            self.each = _cp.cpSpaceEachBody
            self.state = memoryview(_ffi.buffer(self.get_arr.arr, 8 * n * n_s)).cast("d")
            self.load = memoryview(_ffi.buffer(self.set_arr.arr, 8 * n * n_l)).cast("d")
            self.load[:] = array("d", bytes(8 * n * n_l))
            where = {b: i for i, b in enumerate(order)}
            if len(where) != n:
                raise RuntimeError("bodies of the space share an id")
        else:
            order_bodies = list(bodies)
            n = len(order_bodies)
            n_s, n_l = len(STATE_FIELDS), len(LOAD_FIELDS)
            state_off, load_off = tuple(range(n_s)), tuple(range(n_l))
            self.state = array("d", bytes(8 * n * n_s))
            self.load = array("d", bytes(8 * n * n_l))
            self.get_arr = self.set_arr = _Count()
            self.get_data = self.set_data = None
            self.get_fn, self.set_fn = "get", "set"
            self.each = self._each_python
            self._c_bodies = [b._body for b in order_bodies]
            where = {_user_data(b): i for i, b in enumerate(order_bodies)}
        self._n_state, self._n_load = n_s, n_l
        self._state_off = dict(zip(STATE_FIELDS, state_off, strict=True))
        self._load_off = dict(zip(LOAD_FIELDS, load_off, strict=True))
        self._where = where
        for b in bodies:
            self._slot(b)
        self.read()

    def _slot(self, body: pymunk.Body) -> int:
        i = self._where.get(_user_data(body))
        if i is None:
            raise ValueError(f"{body!r} is not in the batch's space")
        return i

    def state_index(self, body: pymunk.Body, field: str) -> int:
        """Index into :attr:`state` of one of ``body``'s :data:`STATE_FIELDS`."""
        return self._slot(body) * self._n_state + self._state_off[field]

    def load_index(self, body: pymunk.Body, field: str) -> int:
        """Index into :attr:`load` of one of ``body``'s :data:`LOAD_FIELDS`."""
        return self._slot(body) * self._n_load + self._load_off[field]

    def read(self) -> None:
        """Read every body's state into :attr:`state`."""
        self.get_arr.num = 0
        self.each(self.c_space, self.get_fn, self.get_data)

    def write(self) -> None:
        """Set every body's force and torque from :attr:`load`."""
        self.set_arr.num = 0
        self.each(self.c_space, self.set_fn, self.set_data)

    def _each_python(self, c_space: Any, fn: str, data: Any) -> None:
        """The body-by-body stand-in for ``cpSpaceEachBody`` with a batch iterator."""
        if fn == "get":
            s = self.state
            for i, b in enumerate(self._c_bodies):
                p = _cp.cpBodyGetPosition(b)
                v = _cp.cpBodyGetVelocity(b)
                s[6 * i : 6 * i + 6] = array(
                    "d", (_cp.cpBodyGetAngle(b), p.x, p.y, v.x, v.y, _cp.cpBodyGetAngularVelocity(b))
                )
        else:
            ld = self.load
            for i, b in enumerate(self._c_bodies):
                _cp.cpBodySetForce(b, (ld[3 * i], ld[3 * i + 1]))
                _cp.cpBodySetTorque(b, ld[3 * i + 2])


class _Count:
    """Stands in for a batch array's element count (the Python path has none)."""

    num = 0


class PymunkEngine(Engine):
    """The trial's world in Pymunk (:class:`~planar_sim.engine.Engine` for ``engine="pymunk"``).

    Builds the space with :func:`build_world`; the state is read and the loads written through
    one :class:`BodyBatch` (Chipmunk's own accessors, so the same doubles as Pymunk's
    properties), and a step is ``protocol.substeps`` calls of ``cpSpaceStep``, each after the
    loads were set again (Chipmunk clears them after every step).

    Parameters
    ----------
    design : GripperDesign
    obj : ObjectSpec
    protocol : TrialProtocol

    Attributes
    ----------
    world : World
        The space and its handles.
    batch : BodyBatch
        The state and load buffers (also :attr:`state` and :attr:`load`).
    """

    name = "pymunk"
    positions_first = True

    def __init__(self, design: GripperDesign, obj: ObjectSpec, protocol: TrialProtocol) -> None:
        world = build_world(design, obj, protocol)
        hand = world.hand
        self.world = world
        self._bodies = {
            "palm": hand.palm,
            "pp1": hand.pp1,
            "dp1": hand.dp1,
            "pp2": hand.pp2,
            "dp2": hand.dp2,
            "belt": hand.belt,
            "object": world.body,
        }
        order = tuple(self._bodies[n] for n in ("pp1", "dp1", "pp2", "dp2", "belt", "palm", "object"))
        self.batch = batch = BodyBatch(world.space, order)
        self.state = batch.state
        self.load = batch.load
        self.y_palm0 = world.y_palm0
        self.tip_target = world.tip_target
        self.tip_centre = hand.tip_centre
        self.belt_offset = hand.belt_offset
        self.object_moment = 0.0 if protocol.static_object else world.body.moment
        self._n_sub = protocol.substeps
        self._h = protocol.dt / protocol.substeps
        each, c_space = batch.each, batch.c_space
        g_fn, g_data, g_arr = batch.get_fn, batch.get_data, batch.get_arr
        s_fn, s_data, s_arr = batch.set_fn, batch.set_data, batch.set_arr
        space_step = _space_step  # the module's handle, read when the engine is built (a benchmark times it)
        h_sub = self._h
        more = range(self._n_sub - 1)

        def step() -> None:
            s_arr.num = 0
            each(c_space, s_fn, s_data)
            space_step(c_space, h_sub)
            for _ in more:
                s_arr.num = 0
                each(c_space, s_fn, s_data)
                space_step(c_space, h_sub)
            g_arr.num = 0
            each(c_space, g_fn, g_data)

        self.step = step  # type: ignore[method-assign]
        set_p, set_v = _cp.cpBodySetPosition, _cp.cpBodySetVelocity
        c_belt, c_palm = hand.belt._body, hand.palm._body
        self.place_belt = lambda x, y: set_p(c_belt, (x, y))  # type: ignore[method-assign]
        self.set_palm_velocity = lambda vy: set_v(c_palm, (0.0, vy))  # type: ignore[method-assign]
        self._c_pivots = [(p._body, tuple(a), c._body) for p, a, c in hand.pivots]
        self._c_ground_shape = world.shape._shape if world.ground is not None else None

    def state_index(self, body: str, field: str) -> int:
        return self.batch.state_index(self._bodies[body], field)

    def load_index(self, body: str, field: str) -> int:
        return self.batch.load_index(self._bodies[body], field)

    def tangential_tip(self, cx: float, cy: float, cd: float, sd: float, v: float) -> None:
        """Set the tip arc's surface velocity so the belt runs round it (see ``tip_surface_velocity``)."""
        self.world.hand.belt_arc.surface_velocity = tip_surface_velocity(
            self.world.shape.point_query, cx, cy, cd, sd, v
        )

    def touches_hand(self) -> bool:
        found = False
        links = self.world.hand.shape_link

        def visit(arb: pymunk.Arbiter) -> None:
            nonlocal found
            a, b = arb.shapes
            if a in links or b in links:
                found = True

        for body in self.world.bodies:  # a sheet's segments too
            body.each_arbiter(visit)
        return found

    def contacts(self) -> tuple[list[str], dict[str, float]]:
        world = self.world
        links = world.hand.shape_link
        forces: dict[str, float] = {}
        dt = world.space.current_time_step or 1.0

        own = set(world.shapes)

        def visit(arb: pymunk.Arbiter) -> None:
            a, b = arb.shapes
            other = b if a in own else a
            name = links.get(other)
            if name is None:
                return
            n = arb.normal
            j = arb.total_impulse
            f = abs(j.x * n.x + j.y * n.y) / dt / NEWTON
            forces[name] = forces.get(name, 0.0) + f

        for body in world.bodies:  # a sheet's segments too
            body.each_arbiter(visit)
        names = sorted(forces)
        return names, {k: forces[k] for k in names}

    def object_bottom(self) -> float:
        return self.world.shape.bb.bottom

    def joint_gap(self, max_gap: float) -> tuple[float, str]:
        gap = 0.0
        for parent, anchor, child in self._c_pivots:
            pp = _cp.cpBodyLocalToWorld(parent, anchor)
            cp = _cp.cpBodyGetPosition(child)
            g = (pp.x - cp.x) ** 2 + (pp.y - cp.y) ** 2
            if g > gap:
                gap = g
        gap = math.sqrt(gap)
        if gap <= max_gap:
            return gap, ""
        for name, (parent, anchor, child) in zip(_PIVOT_NAMES, self.world.hand.pivots, strict=True):
            px, py = parent.local_to_world(anchor)
            cx, cy = child.position
            if (px - cx) ** 2 + (py - cy) ** 2 > max_gap * max_gap:
                return gap, f"{name} joint separated by {math.hypot(px - cx, py - cy):.3g} mm"
        return gap, ""

    def ground_penetration(self) -> float:
        if self._c_ground_shape is None:
            return 0.0
        pen = -_cp.cpShapeGetBB(self._c_ground_shape).b
        return pen if pen > 0.0 else 0.0


_PIVOT_NAMES = ("MP1", "IP1", "MP2", "IP2")
#: Chipmunk's step, as the Pymunk engine calls it (``bench/bench_peers.py`` swaps it to time it).
_space_step = _cp.cpSpaceStep


def tip_surface_velocity(
    query: Any, cx: float, cy: float, cd: float, sd: float, v: float
) -> tuple[float, float]:
    """Surface velocity (world axes, mm/s) of the belt's tip circle for a tangential belt.

    The belt body carries the tip circle at ``v`` (mm/s, towards the palm positive) along the DP
    axis; the belt itself runs round the arc from the outer side to the inner face. At the point
    of the circle facing the object (angle ``phi`` from the DP axis towards the inner face, clamped
    to +-90 deg) the body's motion has the tangential part ``v*sin(phi)``; the missing
    ``v*(1 - sin(phi))`` is returned along the arc's tangent. ``query`` is the object shape's
    ``point_query``, ``(cx, cy)`` the circle centre (mm), ``(cd, sd)`` the DP direction.
    """
    g = query((cx, cy)).gradient  # unit, from the object's nearest point towards the centre
    ux, uy = -g.x, -g.y
    ul_x = ux * cd + uy * sd  # towards the object, in the DP frame (x along the DP, y inner side)
    ul_y = uy * cd - ux * sd
    if ul_x < 0.0:
        ul_x, ul_y = 0.0, (1.0 if ul_y >= 0.0 else -1.0)
    s = v * (1.0 - ul_y)
    tx, ty = -ul_y * s, ul_x * s  # the arc's tangent (counter-clockwise in the DP frame), scaled
    return (tx * cd - ty * sd, tx * sd + ty * cd)
