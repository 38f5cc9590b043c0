"""Optional: the trial loop compiled with numba, with the same results bit for bit.

About half of a trial's time is the Python loop around Chipmunk's steps
(``bench/results/peers.md``). With numba installed (``pip install numba``, or
the ``jit`` extra) and the compiled loop enabled, ``run_trial`` makes most of
its loop steps in one compiled kernel (:mod:`planar_sim._loop_kernel`): the
ramp, the hold and the lift, between two checks. The Python loop still makes
every ``check_every``-th step and the steps that end a phase (the ramp's and
the hold's last, a lift that reaches its cap), and it runs the object tests of
a lift step whose object is falling or near the ground (the kernel hands that
step back, made); so every check, trace row, phase change and end of a trial
happens where it did. The compiled steps compute the same doubles in the same
order and call the same Chipmunk functions, so a trial's result is the same
bit for bit (tested over designs, objects and protocol variants, traces
included); only its ``wall_time`` differs. Measured in
``bench/results/compiled_loop.md``.

Enable it with ``CRAWLERGRIP_JIT=1`` in the environment (read when this module
is first imported; ``1``, ``true``, ``yes`` or ``on`` turn it on, ``0``,
``false``, ``no``, ``off`` or empty leave it off, in any case; any other value
is refused by :func:`env_setting` with an error naming the variable) or
:func:`enable`. A numba that is installed but fails to import is warned about
once, and trials run in the Python loop. It is off by default: numba's import and
the kernel's compilation take 4-5 s in each process that uses it, which one
``crawlergrip simulate`` never wins back. A trial uses the compiled loop only
where it applies (:func:`loop_kernel` says why not otherwise); then the Python
loop runs as before:

- numba importable; a 64-bit x86 or ARM machine that is not Windows (the
  compiled loop passes Chipmunk's vectors the way those calling conventions do);
- Pymunk's batch functions in the layout :class:`planar_sim.world.BodyBatch` expects;
- the default loop configuration: two Pymunk steps per loop step, the palm
  feedback on (not only until contact), a free crawler without the tangential
  tip, no fixed tension;
- a design without transmission friction, with the default MP spring, whose
  tendon model the compiled functions reproduce bit for bit
  (:func:`model_matches`, checked once per design).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import math
import os
import platform
import sys
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError, CrawlergripWarning

__all__ = [
    "available",
    "enable",
    "enabled",
    "env_setting",
    "model_matches",
    "loop_kernel",
    "LoopKernel",
    "stats",
    "ENV_VAR",
]

#: The environment variable that turns the compiled loop on.
ENV_VAR = "CRAWLERGRIP_JIT"
_ON = ("1", "true", "yes", "on")
_OFF = ("", "0", "false", "no", "off")


def env_setting(value: str | None = None) -> bool:
    """Whether ``CRAWLERGRIP_JIT`` (or ``value``) asks for the compiled loop.

    Parameters
    ----------
    value : str, optional
        The text to read; default the variable's value in this process's
        environment (unset: off). Case and surrounding spaces are ignored.

    Raises
    ------
    ArgumentError
        Any value other than ``1/true/yes/on`` and ``0/false/no/off`` or empty,
        naming the variable.
    """
    text = os.environ.get(ENV_VAR, "") if value is None else value
    t = str(text).strip().lower()
    if t in _ON:
        return True
    if t in _OFF:
        return False
    raise ArgumentError(
        ENV_VAR, str(text)[:40], "must be 1, true, yes or on (compiled loop) or 0, false, no, off or empty"
    )


def _from_env() -> tuple[bool, ArgumentError | None]:
    try:
        return env_setting(), None
    except ArgumentError as e:
        return False, e


_on, _bad = _from_env()
_state: dict[str, Any] = {"on": _on, "bad": _bad}
#: Counter for tests and benchmarks: the loop steps made compiled in this process.
stats = {"steps": 0}

_MACHINES = frozenset({"x86_64", "amd64", "aarch64", "arm64"})


def available() -> str:
    """Why the compiled loop cannot run on this machine ("" if it can)."""
    if importlib.util.find_spec("numba") is None:
        return "numba is not installed"
    if sys.platform == "win32" or platform.machine().lower() not in _MACHINES:
        return f"not supported on {sys.platform}/{platform.machine()} (x86-64 or ARM64, not Windows)"
    return ""


def enable(on: bool = True) -> None:
    """Use the compiled loop in later trials of this process and of the worker processes it starts.

    Sets ``CRAWLERGRIP_JIT`` in this process's environment accordingly, so that workers
    started later (the pools of :mod:`analysis` spawn them) turn it on too; each compiles the
    kernel once when it first imports this module's kernel.

    Raises
    ------
    RuntimeError
        ``on`` and :func:`available` says why it cannot run here.
    """
    if on:
        why = available() or _import_failure()
        if why:
            raise RuntimeError(f"the compiled loop cannot run here: {why}")
    _state["on"] = bool(on)
    _state["bad"] = None
    os.environ["CRAWLERGRIP_JIT"] = "1" if on else "0"


def enabled() -> bool:
    """Whether trials use the compiled loop where it applies.

    Raises
    ------
    ArgumentError
        ``CRAWLERGRIP_JIT`` held a value that is neither on nor off (see :func:`env_setting`)
        and :func:`enable` was not called since.
    """
    if _state["bad"] is not None:
        raise _state["bad"]
    return _state["on"]


def _import_failure() -> str:
    """Why numba (and the kernel) cannot be imported and compiled here ("" when it can); tried once."""
    if "broken" not in _state:
        try:
            _kernel()  # import and compile now, not inside the first trial
            _state["broken"] = ""
        except Exception as e:  # noqa: BLE001 - any failure of an optional accelerator means: run in Python
            first = str(e).strip().splitlines()[0][:160] if str(e).strip() else ""
            _state["broken"] = f"numba failed to import ({type(e).__name__}: {first})"
    return _state["broken"]


#: The kernel's argument types, so that :func:`enable` compiles it before any trial (and
#: before a worker pool forks): the trial's buffers, pointers, indices and constants, the
#: steps, and the state carried in and out (see planar_sim._loop_kernel.loop_steps).
_SIGNATURE = (
    "void(f8[::1], f8[::1], i4[::1], i4[::1], u8[::1], i8[::1], f8[::1], f8[::1], f8[::1], f8[::1], "
    "f8[::1], i8, i8, i8, i8, f8[::1], i8[::1], f8[::1], i8[::1], i8[::1], f8[::1], f8[:, ::1], f8[::1], "
    "f8[::1])"
)


@functools.cache
def _kernel() -> Any:
    """The compiled module, with its kernel compiled (once per process)."""
    from . import _loop_kernel as rk

    rk.loop_steps.compile(_SIGNATURE)
    return rk


def model_constants(d: GripperDesign) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The design-only terms of the compiled model functions, by the generated templates' expressions."""
    act = np.array(
        [1 / 4 * math.pi, d.R_M * math.sqrt(2), d.R_M - d.delta, d.R_I * math.sqrt(2), -d.r_I, d.r_I]
    )
    pas = np.array([d.theta_e_ofs, -d.theta_ofs, d.k_e, -d.K_damp])
    xt = np.array([d.r_I, d.r_I * d.theta_ofs, -d.R_M + d.delta])
    return act, pas, xt


@functools.lru_cache(maxsize=256)
def model_matches(design: GripperDesign, n: int = 8) -> bool:
    """The compiled model functions give the generated ones' doubles for ``design`` (random states).

    The compiled loop carries its own copy of eq. 1, the passive torques and eq. 2; this
    compares them with :func:`tendon_model.scalar.scalar_model`'s on ``n`` random states,
    bit for bit, so that a change of the derivation turns the compiled loop off instead of
    changing results.
    """
    from tendon_model.scalar import scalar_model

    rk = _kernel()
    m = scalar_model(design)
    act_c, pas_c, xt_c = model_constants(design)
    rng = np.random.default_rng(0)
    for _ in range(n):
        q = [float(v) for v in rng.uniform(-0.5, 2.5, 4)]
        dq = [float(v) for v in rng.normal(size=4)]
        T = [float(v) for v in rng.uniform(0, 100, 2)]
        if tuple(rk.actuation(*q, *T, act_c)) != m.actuation(*q, *T)[:4]:
            return False
        if tuple(rk.passive(*q, *dq, pas_c)) != m.passive(*q, *dq):
            return False
        if rk.x_t(q[2], q[3], dq[0] * 0.01, xt_c) != m.x_t(q[2], q[3], dq[0] * 0.01):
            return False
    return True


def _address(pointer: Any) -> int:
    from pymunk._chipmunk_cffi import ffi

    return int(ffi.cast("uintptr_t", pointer))


@dataclass
class LoopKernel:
    """One trial's arguments of the compiled loop (see :func:`planar_sim._loop_kernel.loop_steps`).

    ``fv``, ``iv`` and ``ext`` carry the loop's state in and out; ``ev_k``/``ev_m`` the mode
    switches of the last call. ``check_every`` and ``n_ramp`` say which steps the Python loop
    keeps (:meth:`stop`).
    """

    args: tuple
    fv: np.ndarray
    iv: np.ndarray
    ext: np.ndarray
    ev_k: np.ndarray
    ev_m: np.ndarray
    check_every: int
    n_ramp: int
    keep: Any = None  # what the raw pointers point into, kept alive with the kernel

    lc: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(15))
    draws: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((2, 1)))
    lv: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(5))
    qout: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(9))
    lift_of: Any = None  # the draws the lift's arrays were made from

    def start_lift(self, constants: tuple[float, ...], d_angle: Any, d_sign: Any) -> None:
        """The lift's constants (see loop_steps' ``lc``) and disturbance draws, once per lift."""
        self.lc[:] = constants
        self.draws = np.array([d_angle, d_sign], dtype=np.float64)
        self.lift_of = d_angle

    def stop(self, k: int, phase: int) -> int:
        """The first step from ``k`` on that the Python loop makes itself (a check, the ramp's end).

        That is the step after which the loop checks the state (``k + 1`` a multiple of
        ``check_every``) or, in the ramp, the ramp ends (``k + 1 >= n_ramp``); the ends of the
        hold and of the lift the kernel finds itself.
        """
        ce = self.check_every
        nxt = k + (ce - 1 - k % ce)
        return min(nxt, self.n_ramp - 1) if phase == 0 else nxt

    def run(self, phase: int, k_phase: int, k0: int, k1: int) -> tuple[int, bool]:
        """Make loop steps from ``k0`` on, before ``k1``, compiled.

        The state is in ``fv``/``iv``/``ext`` (and ``lv`` in the lift) before and after; the
        mode switches of these steps in ``ev_k``/``ev_m`` (``iv[2]`` of them). Returns the first
        step not made and whether the last step made was handed over for the Python loop's
        object tests (its angles, rates and ``x_t`` in ``qout``).
        """
        self.iv[2] = 0
        self.iv[5] = 0
        args = (self.fv, self.iv, self.ext, self.ev_k, self.ev_m, self.lc, self.draws, self.lv, self.qout)
        _kernel().loop_steps(*self.args, phase, k_phase, k0, k1, *args)
        k = int(self.iv[4])
        stats["steps"] += k - k0
        return k, bool(self.iv[5])


def loop_kernel(
    design: GripperDesign,
    protocol: Any,
    model: Any,
    batch: Any,
    world: Any,
    constants: tuple[float, ...],
    belt: tuple,
) -> tuple[LoopKernel | None, str]:
    """The compiled loop for one trial, or None and why it does not apply.

    Parameters
    ----------
    design, protocol, model, batch, world
        The trial's design, TrialProtocol, ScalarModel, BodyBatch and World.
    constants : tuple of float
        The loop's constants in the order of ``c`` in
        :func:`planar_sim._loop_kernel.loop_steps` (``dt``, ``h_sub``, ``T_max``, ...,
        ``n_ramp``, ``settle``, ``n_settle``, ``n_hold_max``), as the Python loop computed them.
    belt : tuple
        ``belt_step``'s (thresholds, denominators, slopes, offsets).
    """
    if not _state["on"]:
        return None, "off"
    why = available() or _import_failure()
    if why and not _state.get("warned"):
        _state["warned"] = True
        warnings.warn(
            f"CRAWLERGRIP_JIT is set but the compiled loop cannot run here ({why}); "
            "trials run in the Python loop, with the same results",
            CrawlergripWarning,
            stacklevel=3,
        )
    P = protocol
    if not why:
        unsupported = (
            (P.substeps != 2, "substeps != 2"),
            (P.fixed_tension is not None, "a fixed tension"),
            (
                not P.palm_feedback or P.palm_feedback_until_contact,
                "the palm feedback is off or ends at contact",
            ),
            (P.crawler_blocked or P.belt_tip_tangential, "a blocked crawler or a tangential tip"),
            (model.has_friction, "transmission friction"),
            (design.literal_mp_spring, "the literal MP spring"),
            (not batch.native, "Pymunk's batch layout"),
            (len(world.bodies) > 1, "an object of several bodies (a sheet)"),
        )
        why = next((reason for bad, reason in unsupported if bad), "")
    if not why and not model_matches(design):
        why = "the compiled model differs from the generated one"
    if why:
        return None, why
    h = world.hand
    pp1, dp1, pp2, dp2, belt_body, palm, ob = h.pp1, h.dp1, h.pp2, h.dp2, h.belt, h.palm, world.body
    si, li = batch.state_index, batch.load_index
    idx = [si(x, "angle") for x in (pp1, dp1, pp2, dp2)] + [si(x, "w") for x in (pp1, dp1, pp2, dp2)]
    idx += [si(dp2, "x"), si(dp2, "y")]
    idx += [si(belt_body, f) for f in ("x", "y", "vx", "vy")] + [si(dp2, "vx"), si(dp2, "vy")]
    idx += [li(belt_body, "fx"), li(belt_body, "fy"), li(dp2, "fx"), li(dp2, "fy")]
    idx += [li(x, "torque") for x in (pp1, dp1, pp2, dp2)]
    idx += [si(dp1, "y"), si(dp1, "vy"), si(dp2, "vy")]
    idx += [li(ob, "fx"), li(ob, "fy"), li(ob, "torque"), si(ob, "x"), si(ob, "y")]
    from pymunk._chipmunk_cffi import ffi

    pointers = [
        world.space._space,
        batch.get_fn,
        batch.get_data,
        batch.set_fn,
        batch.set_data,
        belt_body._body,
        palm._body,
    ]
    bu_r, bu_den, bu_s, bu_o = belt
    args = (
        np.frombuffer(batch.state, dtype=np.float64),
        np.frombuffer(batch.load, dtype=np.float64),
        np.frombuffer(ffi.buffer(batch.get_arr, 4), dtype=np.int32),
        np.frombuffer(ffi.buffer(batch.set_arr, 4), dtype=np.int32),
        np.array([_address(p) for p in pointers], dtype=np.uint64),
        np.array(idx, dtype=np.int64),
        np.array(constants, dtype=np.float64),
        *model_constants(design),
        np.array([*bu_r, *bu_den, *bu_o, *bu_s], dtype=np.float64),
    )
    n_ramp = int(constants[17])
    ce = int(P.check_every)
    kernel = LoopKernel(
        args,
        np.zeros(6),
        np.zeros(8, dtype=np.int64),
        np.zeros(8),
        np.zeros(ce, dtype=np.int64),
        np.zeros(ce, dtype=np.int64),
        ce,
        n_ramp,
        keep=(world, batch),
    )
    return kernel, ""
