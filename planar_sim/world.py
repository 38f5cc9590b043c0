"""The Pymunk engine of a trial (``engine="pymunk"``, the default): Chipmunk through Pymunk, in mm, g and s.

:class:`PymunkEngine` is the :class:`~planar_sim.engine.Engine` a trial runs on by
default: the scene of :func:`~planar_sim.scene.build_world` (:mod:`planar_sim.scene`:
the ground, the object, the hand of :mod:`planar_sim.hand`), its bodies' state read and
their loads written through one :class:`~planar_sim.body_batch.BodyBatch`
(:mod:`planar_sim.body_batch`), stepped by Chipmunk. The units are
:mod:`planar_sim.units`' (the public API stays in SI). The names of those modules that
users and tests know from here (``World``, ``build_world``, ``BodyBatch``, the units, ...)
are importable from this module too.
"""

from __future__ import annotations

import math
from typing import Any

import pymunk
from pymunk._chipmunk_cffi import ffi as _ffi
from pymunk._chipmunk_cffi import lib as _cp

from tendon_model.design import GripperDesign

from .body_batch import LOAD_FIELDS, STATE_FIELDS, BodyBatch
from .body_batch import _native_layout as _native_layout  # the probed batch layout (tests)
from .engine import Engine
from .objects import ObjectSpec
from .protocol import TrialProtocol
from .scene import MAX_SHEET_OMEGA_H, SHEET_FILTER, World, build_sheet_chain, build_world, start_palm_height
from .units import GRAVITY, KG, MM, NEWTON, NEWTON_METRE

__all__ = [
    "PymunkEngine",
    "tip_surface_velocity",
    "World",
    "build_world",
    "build_sheet_chain",
    "start_palm_height",
    "BodyBatch",
    "STATE_FIELDS",
    "LOAD_FIELDS",
    "SHEET_FILTER",
    "MAX_SHEET_OMEGA_H",
    "MM",
    "KG",
    "NEWTON",
    "NEWTON_METRE",
    "GRAVITY",
]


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
    substep_dt : float
        One Pymunk step, s (``protocol.dt / protocol.substeps``).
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
        self.substep_dt = self._h
        each, c_space = batch.each, batch.c_space
        g_fn, g_data, g_arr = batch.get_fn, batch.get_data, batch.get_arr
        s_fn, s_data, s_arr = batch.set_fn, batch.set_data, batch.set_arr
        space_step = _space_step  # the module's handle, read when the engine is built (a benchmark times it)
        self._chipmunk_step = space_step is _cp.cpSpaceStep
        h_sub = self._h
        more = range(self._n_sub - 1)

        def step(_h: Any = None) -> None:  # _h: the trial step's engine argument (loop_ops), unused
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
        # The same operations as the trial step calls them (loop_ops), without an adapter's call.
        self._direct = {
            "engine_step": (step, step),
            "place_belt": (self.place_belt, lambda _h, x, y: set_p(c_belt, (x, y))),
            "set_palm_velocity": (self.set_palm_velocity, lambda _h, vy: set_v(c_palm, (0.0, vy))),
        }
        self._c_pivots = [(p._body, tuple(a), c._body) for p, a, c in hand.pivots]
        self._c_ground_shape = world.shape._shape if world.ground is not None else None

    def loop_pointers(self) -> dict[str, int]:
        """Chipmunk's addresses the compiled step's operations call (``planar_sim._chipmunk_ops.POINTERS``).

        Empty when those operations would not do what :meth:`loop_ops` does: the batch is
        not Pymunk's own (:attr:`BodyBatch.native`), Chipmunk's step was swapped when the
        engine was built, or an operation was replaced on the engine since.
        """
        attrs = {"engine_step": "step", "place_belt": "place_belt", "set_palm_velocity": "set_palm_velocity"}
        own = all(getattr(self, attrs[n]) is o for n, (o, _) in self._direct.items())
        b = self.batch
        if not (b.native and own and self._chipmunk_step):
            return {}

        def address(p: Any) -> int:
            return int(_ffi.cast("uintptr_t", p))

        hand = self.world.hand
        return {
            **{n: address(_ffi.addressof(_cp, n)) for n in ("cpSpaceStep", "cpSpaceEachBody")},
            **{n: address(_ffi.addressof(_cp, n)) for n in ("cpBodySetPosition", "cpBodySetVelocity")},
            "space": address(b.c_space),
            "get_fn": address(b.get_fn),
            "get_data": address(b.get_data),
            "get_num": address(b.get_arr),  # a batch array's first field is its element count
            "set_fn": address(b.set_fn),
            "set_data": address(b.set_data),
            "set_num": address(b.set_arr),
            "belt": address(hand.belt._body),
            "palm": address(hand.palm._body),
            "substeps": self._n_sub,
        }

    def state_index(self, body: str, field: str) -> int:
        return self.batch.state_index(self._bodies[body], field)

    def loop_ops(self) -> dict[str, Any]:
        """:meth:`Engine.loop_ops`, Chipmunk's calls made directly (each one a Python call less per step).

        An operation replaced on the engine after it was built (a test's wrapper of
        :meth:`step`) is called through :meth:`Engine.loop_ops`' adapter instead.
        """
        ops = super().loop_ops()
        attrs = {"engine_step": "step", "place_belt": "place_belt", "set_palm_velocity": "set_palm_velocity"}
        for name, (own, direct) in self._direct.items():
            if getattr(self, attrs[name]) is own:
                ops[name] = direct
        return ops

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
