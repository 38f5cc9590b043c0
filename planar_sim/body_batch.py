"""The state of every body of a Pymunk space read, and every body's load set, in one Chipmunk call each."""

from __future__ import annotations

import functools
from array import array
from collections.abc import Callable, Sequence
from typing import Any

import pymunk
from pymunk._chipmunk_cffi import ffi as _ffi
from pymunk._chipmunk_cffi import lib as _cp

__all__ = ["BodyBatch", "STATE_FIELDS", "LOAD_FIELDS"]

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
