"""The Pymunk engine's operations compiled by numba: what the trial step calls, as Chipmunk's C calls.

These are the compiled counterparts of :meth:`planar_sim.world.PymunkEngine.loop_ops`, with
the same names (:data:`planar_sim.step.ENGINE_OPS`): :mod:`planar_sim.jit` compiles
:func:`planar_sim.step.loop_steps` with them as its globals. Their first argument ``eh`` is
``(pointers, h_sub)``: a uint64 array of Chipmunk's addresses (:data:`POINTERS` in order) and
the Pymunk step, s. They call Chipmunk's functions at addresses read from that array (taken
from Pymunk's cffi library), so nothing process-specific is compiled in and numba can keep
the compiled code on disk. A pointer is passed as a 64-bit integer and a ``cpVect`` argument
as two doubles: the same registers on x86-64 System V and on AArch64, the platforms
:func:`planar_sim.jit.available` allows.

Imported by the compiled kernel only (it imports numba).
"""

from __future__ import annotations

from typing import Any

import numba
from llvmlite import ir
from numba import types
from numba.core.extending import intrinsic

__all__ = ["POINTERS", "engine_step", "place_belt", "set_palm_velocity", "touches_hand", "tangential_tip"]

#: The addresses in ``eh[0]``, in order: Chipmunk's functions, the space, the batch's read and
#: write (iterator, data, count), the belt and palm bodies; then the number of Pymunk steps.
POINTERS = (
    "cpSpaceStep",
    "cpSpaceEachBody",
    "cpBodySetPosition",
    "cpBodySetVelocity",
    "space",
    "get_fn",
    "get_data",
    "get_num",
    "set_fn",
    "set_data",
    "set_num",
    "belt",
    "palm",
    "substeps",
)
_STEP, _EACH, _SET_POS, _SET_VEL, _SPACE, _GET_FN, _GET_DATA, _GET_NUM = range(8)
_SET_FN, _SET_DATA, _SET_NUM, _BELT, _PALM, _N_SUB = range(8, 14)

_I64 = ir.IntType(64)
_DBL = ir.DoubleType()


def _call(builder: Any, values: Any, llvm_args: list) -> None:
    """Call the C function ``void(*llvm_args)`` at the address ``values[0]`` with ``values[1:]``."""
    fn = builder.inttoptr(values[0], ir.FunctionType(ir.VoidType(), llvm_args).as_pointer())
    builder.call(fn, list(values[1:]))


@intrinsic
def _call_pd(typingctx: Any, address: Any, p: Any, d: Any) -> Any:
    """``f(p, d)`` at ``address``: ``cpSpaceStep(space, dt)``."""

    def codegen(context: Any, builder: Any, signature: Any, values: Any) -> Any:
        _call(builder, values, [_I64, _DBL])
        return context.get_dummy_value()

    return types.void(types.uint64, types.uint64, types.float64), codegen


@intrinsic
def _call_ppp(typingctx: Any, address: Any, a: Any, b: Any, c: Any) -> Any:
    """``f(a, b, c)`` at ``address``, three pointers: ``cpSpaceEachBody(space, func, data)``."""

    def codegen(context: Any, builder: Any, signature: Any, values: Any) -> Any:
        _call(builder, values, [_I64, _I64, _I64])
        return context.get_dummy_value()

    return types.void(types.uint64, types.uint64, types.uint64, types.uint64), codegen


@intrinsic
def _call_pdd(typingctx: Any, address: Any, p: Any, x: Any, y: Any) -> Any:
    """``f(p, (x, y))`` at ``address``, the vector as two doubles: ``cpBodySetPosition``, ``...Velocity``."""

    def codegen(context: Any, builder: Any, signature: Any, values: Any) -> Any:
        _call(builder, values, [_I64, _DBL, _DBL])
        return context.get_dummy_value()

    return types.void(types.uint64, types.uint64, types.float64, types.float64), codegen


@intrinsic
def _clear_count(typingctx: Any, address: Any) -> Any:
    """``*(int *)address = 0``: a batch array's element count (``pmFloatArray.num``)."""

    def codegen(context: Any, builder: Any, signature: Any, values: Any) -> Any:
        ptr = builder.inttoptr(values[0], ir.IntType(32).as_pointer())
        builder.store(ir.Constant(ir.IntType(32), 0), ptr)
        return context.get_dummy_value()

    return types.void(types.uint64), codegen


@numba.njit(cache=True)
def engine_step(eh):
    """:meth:`PymunkEngine.step`: per Pymunk step the loads set and ``cpSpaceStep``; then the state read."""
    p, h = eh
    for _ in range(p[_N_SUB]):
        _clear_count(p[_SET_NUM])
        _call_ppp(p[_EACH], p[_SPACE], p[_SET_FN], p[_SET_DATA])
        _call_pd(p[_STEP], p[_SPACE], h)
    _clear_count(p[_GET_NUM])
    _call_ppp(p[_EACH], p[_SPACE], p[_GET_FN], p[_GET_DATA])


@numba.njit(cache=True)
def place_belt(eh, x, y):
    """:meth:`PymunkEngine.place_belt`: ``cpBodySetPosition(belt, (x, y))``, mm."""
    p = eh[0]
    _call_pdd(p[_SET_POS], p[_BELT], x, y)


@numba.njit(cache=True)
def set_palm_velocity(eh, vy):
    """:meth:`PymunkEngine.set_palm_velocity`: ``cpBodySetVelocity(palm, (0, vy))``, mm/s."""
    p = eh[0]
    _call_pdd(p[_SET_VEL], p[_PALM], 0.0, vy)


@numba.njit(cache=True)
def touches_hand(eh):
    """Never called compiled: a trial whose feedback ends at contact runs in Python (planar_sim.jit)."""
    return False


@numba.njit(cache=True)
def tangential_tip(eh, cx, cy, cd, sd, v):
    """Never called compiled: a trial with the tangential tip runs in Python (planar_sim.jit)."""
    return None
