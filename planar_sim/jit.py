"""The trial step compiled with numba: the same code as the Python loop's, the same results bit for bit.

About half of a trial's time is the Python loop around Chipmunk's steps
(``bench/results/peers.md``). With numba installed (the ``jit`` extra) a trial can run
its steps compiled: :func:`planar_sim.step.loop_steps`, the one definition of the step
that the Python loop runs too, compiled by numba with its globals bound to the design's
step functions (:func:`tendon_model.scalar.step_model`, compiled from their generated
source) and to Chipmunk's C functions (:mod:`planar_sim._chipmunk_ops`, the compiled
counterparts of :meth:`planar_sim.world.PymunkEngine.loop_ops`). Every step runs compiled
(the ramp, the hold and the lift, up to each check); between two calls the trial loop
(:mod:`planar_sim.trial_loop`) runs the checks, traces, phase changes and the ground test
of a lift near the ground, as it does around the Python loop. numba compiles without
fast-math and calls the same ``sin``, ``cos``, ``tanh`` and ``exp``, so a trial's result is
the same bit for bit (every field but ``wall_time``; ``tests/unit/planar_sim/test_jit.py``).
Measured in ``bench/results/compiled_loop.md``.

The kernel is a module this package writes, from ``loop_steps``' source and the model
functions' (keyed by a hash of them, of :mod:`planar_sim._chipmunk_ops` and of the numba
and Python versions), into ``<cache>/jit`` (:func:`tendon_model.scalar.cache_dir`), where
numba keeps its compiled code: the first process on a machine compiles it (several seconds),
later ones load it (about a second with numba's import). Where that directory cannot be
written it is compiled in memory in each process.

When it is used (``CRAWLERGRIP_JIT``, read when this module is first imported):

``1``, ``true``, ``yes``, ``on``
    Always (a numba that cannot run here is warned about once; trials run in Python).
``0``, ``false``, ``no``, ``off``
    Never.
unset, empty or ``auto`` (the default)
    Where its start-up is paid back: a process that is about to run at least
    :data:`PAYBACK_TRIALS` trials turns it on (:func:`auto`), when numba can run here.
    Study workers (:mod:`analysis.study`) and batch scoring (:func:`analysis.batch.evaluate_batch`
    of a score function) do; a single ``crawlergrip simulate`` or ``run_trial`` stays in Python.

Any other value is refused by :func:`env_setting`, naming the variable. :func:`enable` turns
it on or off in a program (and sets the variable, so that worker processes started later
follow). A trial runs compiled only where the compiled step applies (:func:`why_not` says
why not otherwise; then the Python loop runs the same code):

- numba importable; a 64-bit x86 or ARM machine that is not Windows (the operations pass
  Chipmunk's vectors the way those calling conventions do);
- the Pymunk engine (MuJoCo's runs the Python loop) with Pymunk's own batch layout
  (:class:`planar_sim.body_batch.BodyBatch`) and its own operations;
- a palm feedback that does not end at contact, and no tangential tip: these ask the engine
  (its contacts, its point query) every step, which the compiled step cannot.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.util
import inspect
import os
import platform
import sys
import types
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError, CrawlergripWarning
from tendon_model.scalar import StepModel, cache_dir, step_model

from . import step as _step
from . import step_args as _args

__all__ = [
    "available",
    "auto",
    "auto_while",
    "enable",
    "enabled",
    "env_setting",
    "env_mode",
    "mode",
    "compiled_loop",
    "CompiledLoop",
    "why_not",
    "kernel",
    "stats",
    "ENV_VAR",
    "PAYBACK_TRIALS",
]

#: The environment variable that chooses when the compiled loop is used.
ENV_VAR = "CRAWLERGRIP_JIT"
_ON = ("1", "true", "yes", "on")
_OFF = ("0", "false", "no", "off")
_AUTO = ("", "auto")

#: Trials a process must be about to run for :func:`auto` to turn the compiled loop on (two
#: design scores): its start-up (numba's import and the kernel's load from numba's cache, about
#: 0.7 s) is paid back after about 15 trials, the first compilation on a machine (about 7 s,
#: once per version) after about 150; ``bench/results/compiled_loop.md``, "Start-up and break-even".
PAYBACK_TRIALS = 60


def env_mode(value: str | None = None) -> str:
    """``"on"``, ``"off"`` or ``"auto"``: what ``CRAWLERGRIP_JIT`` (or ``value``) asks for.

    Parameters
    ----------
    value : str, optional
        The text to read; default the variable's value in this process's environment
        (unset: ``"auto"``). Case and surrounding spaces are ignored.

    Raises
    ------
    ArgumentError
        Any value other than ``1/true/yes/on``, ``0/false/no/off``, ``auto`` or empty,
        naming the variable.
    """
    text = os.environ.get(ENV_VAR, "") if value is None else value
    t = str(text).strip().lower()
    if t in _ON:
        return "on"
    if t in _OFF:
        return "off"
    if t in _AUTO:
        return "auto"
    raise ArgumentError(
        ENV_VAR,
        str(text)[:40],
        "must be 1, true, yes or on (compiled loop) or 0, false, no, off (Python loop) or auto or empty",
    )


def env_setting(value: str | None = None) -> bool:
    """Whether ``CRAWLERGRIP_JIT`` (or ``value``) turns the compiled loop on for every trial.

    False for the off values and for auto (see :func:`env_mode`, which raises as this does).
    """
    return env_mode(value) == "on"


def _from_env() -> tuple[str, ArgumentError | None]:
    try:
        return env_mode(), None
    except ArgumentError as e:
        return "off", e


_mode, _bad = _from_env()
_state: dict[str, Any] = {"mode": _mode, "on": _mode == "on", "bad": _bad}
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
    """Use the compiled loop in later trials of this process and of the worker processes it starts (or not).

    Sets ``CRAWLERGRIP_JIT`` in this process's environment to ``1`` or ``0``, so that workers
    started later follow; turning it on compiles (or loads) the kernel now, before any trial
    and before a worker pool forks.

    Raises
    ------
    RuntimeError
        ``on`` and :func:`available` says why it cannot run here (or numba fails to import).
    """
    if on:
        why = available() or _import_failure()
        if why:
            raise RuntimeError(f"the compiled loop cannot run here: {why}")
    _state.update(mode="on" if on else "off", on=bool(on), bad=None)
    os.environ[ENV_VAR] = "1" if on else "0"


def mode() -> str:
    """``"on"``, ``"off"`` or ``"auto"``: this process's setting (the environment's, or :func:`enable`'s)."""
    if _state["bad"] is not None:
        raise _state["bad"]
    return _state["mode"]


def enabled() -> bool:
    """Whether trials use the compiled loop where it applies (on, or auto and turned on by :func:`auto`).

    Raises
    ------
    ArgumentError
        ``CRAWLERGRIP_JIT`` held a value that is neither on, off nor auto (see
        :func:`env_mode`) and :func:`enable` was not called since.
    """
    if _state["bad"] is not None:
        raise _state["bad"]
    return _state["on"]


def auto(trials: float) -> bool:
    """Turn the compiled loop on in this process if it pays back here: ``trials`` trials to come.

    In auto mode (:func:`mode`) it turns on, loading the kernel now, when ``trials`` is at
    least :data:`PAYBACK_TRIALS` and numba can run here (silently staying off where it
    cannot); ``CRAWLERGRIP_JIT`` on or off (or :func:`enable`) decides instead when set. It
    does not change the environment, so processes started later decide for themselves.

    Parameters
    ----------
    trials : float
        How many trials this process is about to run (``math.inf`` for a study worker).

    Returns
    -------
    bool
        Whether trials use the compiled loop now.
    """
    if mode() == "auto" and not _state["on"] and trials >= PAYBACK_TRIALS:
        _state["on"] = not (available() or _import_failure())
    return _state["on"]


@contextlib.contextmanager
def auto_while(trials: float) -> Iterator[bool]:
    """:func:`auto` for the body of a ``with`` block; whether trials used it before is restored after.

    Parameters
    ----------
    trials : float
        How many trials the block is about to run (``math.inf`` for a study worker).

    Yields
    ------
    bool
        Whether trials use the compiled loop in the block.
    """
    before = _state["on"]
    try:
        yield auto(trials)
    finally:
        _state["on"] = before


def _import_failure() -> str:
    """Why numba (and the kernel) cannot be imported and compiled here ("" when it can); tried once."""
    if "broken" not in _state:
        try:
            kernel()  # import numba and compile (or load) the default design's kernel now
            _state["broken"] = ""
        except Exception as e:  # noqa: BLE001 - any failure of an optional accelerator means: run in Python
            first = str(e).strip().splitlines()[0][:160] if str(e).strip() else ""
            _state["broken"] = f"numba failed to import ({type(e).__name__}: {first})"
    return _state["broken"]


def why_not(protocol: Any, eng: Any) -> str:
    """Why a trial under ``protocol`` on ``eng`` cannot run compiled ("" if it can; and :func:`available`)."""
    if eng.name != "pymunk":
        return f"the {eng.name} engine (its operations are Python)"
    if protocol.palm_feedback_until_contact:
        return "the palm feedback ends at contact (the engine's contact query, every step)"
    if protocol.belt_tip_tangential and not protocol.crawler_blocked:
        return "the tangential tip (the engine's point query, every step)"
    if not eng.loop_pointers():
        return "the engine's batch or operations are not Chipmunk's own (BodyBatch.native, a wrapped step)"
    return ""


def compiled_loop(design: GripperDesign, protocol: Any, model: StepModel, eng: Any) -> CompiledLoop | None:
    """The compiled loop of one trial, or None where it does not run (the Python loop runs then).

    Parameters
    ----------
    design : GripperDesign
        The trial's design.
    protocol : TrialProtocol
        The trial's protocol.
    model : StepModel
        The design's step functions.
    eng : Engine
        The trial's engine, as built.
    """
    if not _state["on"]:
        return None
    why = available() or _import_failure()
    if why:
        if not _state.get("warned"):
            _state["warned"] = True
            warnings.warn(
                f"CRAWLERGRIP_JIT is set but the compiled loop cannot run here ({why}); "
                "trials run in the Python loop, with the same results",
                CrawlergripWarning,
                stacklevel=3,
            )
        return None
    if why_not(protocol, eng):
        return None
    return CompiledLoop(kernel(model), eng, protocol.check_every)


class CompiledLoop:
    """:func:`planar_sim.step.loop_steps` compiled, for one trial (as :class:`planar_sim.step.PythonLoop`).

    Parameters
    ----------
    fn : numba dispatcher
        The compiled ``loop_steps`` of the trial's model variant (:func:`kernel`).
    eng : PymunkEngine
        The trial's engine: its buffers as arrays, its Chipmunk pointers.
    n_events : int
        Room for the mode switches of one call (``check_every``).
    """

    compiled = True

    def __init__(self, fn: Any, eng: Any, n_events: int) -> None:
        from ._chipmunk_ops import POINTERS

        pointers = eng.loop_pointers()
        st = np.frombuffer(eng.state, dtype=np.float64)
        ld = np.frombuffer(eng.load, dtype=np.float64)
        eh = (np.array([pointers[n] for n in POINTERS], dtype=np.uint64), float(eng.substep_dt))
        ev_k = self.ev_k = np.zeros(n_events, dtype=np.int64)
        ev_m = self.ev_m = np.zeros(n_events, dtype=np.int64)
        self.keep = eng  # what the pointers point into

        def run(k: int, k_end: int, phase: int, k_phase: int, s: tuple, *fixed: tuple) -> tuple:
            c, ci, draws, terms = fixed
            d_angle, d_sign = draws
            out = fn(k, k_end, phase, k_phase, s, st, ld, c, ci, eh, d_angle, d_sign, ev_k, ev_m, *terms)
            stats["steps"] += out[0] - k
            return out

        self.run = run

    @staticmethod
    def draws(d_angle: list[float], d_sign: list[float]) -> tuple[np.ndarray, np.ndarray]:
        """The lift's draws as the compiled step reads them (float64 arrays, the same doubles)."""
        return np.asarray(d_angle, dtype=np.float64), np.asarray(d_sign, dtype=np.float64)


def kernel(model: StepModel | None = None) -> Any:
    """The compiled ``loop_steps`` for ``model``'s variant (default: the paper design's), compiled once.

    The first call per variant and process imports numba and compiles the kernel, or loads it
    from numba's cache (see the module notes).
    """
    if model is None:
        model = step_model(GripperDesign.paper_optimum())
    names = _step.MODEL_FUNCTIONS
    return _kernel(tuple(model.sources[n] for n in names), tuple(len(model.terms[n]) for n in names))


_HEADER = '''"""The trial step compiled by numba (key {key}): written by planar_sim.jit; do not edit.

planar_sim.step.loop_steps as it is written, with a model variant's step functions
(tendon_model.scalar.step_model) and the Pymunk engine's compiled operations
(planar_sim._chipmunk_ops) as its globals.
"""

from math import *  # noqa: F403 - the names of the generated model functions

import numba

from planar_sim._chipmunk_ops import engine_step, place_belt, set_palm_velocity, tangential_tip, touches_hand
from planar_sim.step import BOTTOM, CAP, FELL, HOLD_END, RUN

_njit = numba.njit(cache=CACHE)  # noqa: F821 - set by planar_sim.jit before this runs
'''


@functools.lru_cache(maxsize=8)
def _kernel(sources: tuple[str, ...], lengths: tuple[int, ...]) -> Any:
    import numba

    from . import _chipmunk_ops

    body = "\n\n".join(f"@_njit\n{src}" for src in (*sources, inspect.getsource(_step.loop_steps)))
    h = hashlib.sha256(body.encode())
    for part in (Path(_chipmunk_ops.__file__).read_bytes(), numba.__version__.encode(), sys.version.encode()):
        h.update(part)
    key = h.hexdigest()[:20]
    module = _load(_HEADER.format(key=key) + "\n\n" + body + "\n", f"crawlergrip_kernel_{key}")
    fn = module.loop_steps
    fn.compile(_signature(lengths))  # or load it from numba's cache; trials pass these types
    return fn


def _load(text: str, name: str) -> types.ModuleType:
    """The kernel module from ``<cache>/jit/<name>.py`` (written if missing), or in memory if that fails."""
    path = cache_dir() / "jit" / f"{name}.py"
    try:
        if not path.is_file() or path.read_text() != text:
            from tendon_model.io import atomic_write_text

            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(path, text)
        spec = importlib.util.spec_from_file_location(name, path)
        if spec is None or spec.loader is None:
            raise OSError(f"cannot import {path}")
        module = importlib.util.module_from_spec(spec)
        module.CACHE = True  # type: ignore[attr-defined]
        sys.modules[name] = module
        spec.loader.exec_module(module)
        return module
    except OSError:  # a read-only cache: compile in memory, in each process
        sys.modules.pop(name, None)
        module = types.ModuleType(name)
        module.CACHE = False  # type: ignore[attr-defined]
        exec(compile(text, f"<{name}>", "exec"), module.__dict__)  # the text written above
        return module


def _signature(lengths: tuple[int, ...]) -> tuple:
    """The kernel's argument types, from sample arguments built as a trial builds them."""
    import numba

    from ._chipmunk_ops import POINTERS

    params = inspect.signature(_args.constants).parameters
    sizes = _args.TUPLE_SIZES
    c = _args.constants(**{n: (0.0,) * sizes[n] if n in sizes else 0.0 for n in params})
    flags = {n: 0 for n in inspect.signature(_args.int_constants).parameters if n != "index"}
    ci = _args.int_constants(**flags, index=dict.fromkeys(_args.INDICES, 0))
    f8, i8 = np.zeros(1), np.zeros(1, dtype=np.int64)
    eh = (np.zeros(len(POINTERS), dtype=np.uint64), 0.0)
    terms = tuple((0.0,) * n for n in lengths)
    sample = (0, 0, 0, 0, _args.initial_state(0.0, True, 0.0), f8, f8, c, ci, eh, f8, f8, i8, i8, *terms)
    return tuple(numba.typeof(a) for a in sample)
