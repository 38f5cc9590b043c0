"""The compiled trial loop (planar_sim.jit): the same code as the Python loop, the same trials bit for bit."""

from __future__ import annotations

import dataclasses
import inspect
import sys
from pathlib import Path

import numpy as np
import pytest

import planar_sim.trial as trial_mod
from planar_sim import jit, run_trial, run_trials, step
from planar_sim.engine import engine_settings
from planar_sim.engines import build_engine
from planar_sim.objects import parse_object
from planar_sim.protocol import TrialProtocol
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.scalar import scalar_model, step_model

pytest.importorskip("numba")
pytestmark = pytest.mark.skipif(bool(jit.available()), reason=jit.available() or "available")

PAPER = GripperDesign.paper_optimum()


@pytest.fixture
def compiled(monkeypatch):
    """Trials in the test body use the compiled loop; afterwards it and the environment are as before."""
    before = dict(jit._state)
    monkeypatch.delenv("CRAWLERGRIP_JIT", raising=False)  # enable() sets it; restored after the test
    jit.enable(True)
    yield
    jit._state.clear()
    jit._state.update(before)


def _without_wall_time(r):
    d = dataclasses.asdict(r)
    d.pop("wall_time")
    traces = d.pop("traces") or {}
    return d, traces


def _assert_same(a, b):
    da, ta = _without_wall_time(a)
    db, tb = _without_wall_time(b)
    assert da == db
    assert set(ta) == set(tb)
    for name in ta:
        assert np.array_equal(ta[name], tb[name]), name


def _python_then_compiled(design, obj, **kw):
    jit.enable(False)
    steps = jit.stats["steps"]
    a = run_trial(design, obj, **kw)
    assert jit.stats["steps"] == steps  # the Python loop counts nothing
    jit.enable(True)
    b = run_trial(design, obj, **kw)
    return a, b, jit.stats["steps"] - steps


FRICTION = PAPER.replace(mu_t=0.1, F_sl=0.5, tau_f=0.002)


@pytest.mark.parametrize(
    ("design", "obj"),
    [
        (PAPER, "box:50x10"),
        (PAPER, "box:150x30"),
        (GripperDesign.from_vector(DESIGN_SPACE.sample(4, seed=1)[0]), "box:50x30"),  # a power grasp
        (GripperDesign.from_vector(DESIGN_SPACE.sample(4, seed=1)[2]), "cyl:8"),  # ejected
        (GripperDesign.from_vector(DESIGN_SPACE.sample(4, seed=1)[0]), "box:150x10"),  # dropped in the lift
        (FRICTION, "cyl:80"),  # transmission friction (the friction template compiled)
        (PAPER.replace(literal_mp_spring=True), "box:50x10"),  # the other model variant
        (PAPER, "sheet:120x2/9@rubber"),  # an object of several bodies
    ],
)
def test_compiled_loop_gives_the_python_loops_trial_bit_for_bit(compiled, design, obj):
    a, b, steps = _python_then_compiled(design, obj, seed=3, trace=True)
    assert steps == a.steps > 0  # every step ran compiled, or the test would prove nothing
    _assert_same(a, b)


@pytest.mark.parametrize(
    "change",
    [
        dict(static_object=True),
        dict(ground=False),
        dict(disturbance="inertial"),
        dict(lift=False),
        dict(crawler_blocked=True),
        dict(substeps=4),
        dict(fixed_tension=30.0),
        dict(palm_feedback=False),
        dict(palm_feedforward=False, check_every=7, trace_every=3),
    ],
)
def test_protocol_variants_give_the_same_trials(compiled, change):
    P = TrialProtocol(**change)
    a, b, steps = _python_then_compiled(PAPER, "box:150x30", seed=1, protocol=P, trace=True)
    assert steps == a.steps > 0
    _assert_same(a, b)


def test_branched_lifts_compiled_are_the_same(compiled):
    jit.enable(False)
    plain = run_trials(PAPER, "cyl:80", seeds=[0, 1, 2])
    jit.enable(True)
    steps = jit.stats["steps"]
    fast = run_trials(PAPER, "cyl:80", seeds=[0, 1, 2])
    assert jit.stats["steps"] - steps == fast[-1].steps  # this process's trial, every step (the rest forked)
    for a, b in zip(plain, fast, strict=True):
        _assert_same(a, b)


@pytest.mark.parametrize(
    ("change", "why"),
    [
        (dict(palm_feedback_until_contact=True), "ends at contact"),
        (dict(belt_tip_tangential=True), "tangential tip"),
    ],
)
def test_options_that_ask_the_engine_every_step_run_in_python(compiled, change, why):
    P = TrialProtocol(**change)
    a, b, steps = _python_then_compiled(PAPER, "box:150x30", seed=0, protocol=P)
    assert steps == 0
    _assert_same(a, b)
    eng = build_engine(engine_settings(None), PAPER, parse_object("box:150x30"), P)
    assert why in jit.why_not(P, eng)


def test_a_wrapped_engine_step_runs_in_python_through_the_wrapper(compiled, monkeypatch):
    """A test's wrapper of Engine.step must be called: the compiled operations would bypass it."""
    calls = []

    def build(settings, design, obj, protocol):
        eng = build_engine(settings, design, obj, protocol)
        plain = eng.step

        def counted() -> None:
            calls.append(1)
            plain()

        eng.step = counted
        assert "not Chipmunk's own" in jit.why_not(protocol, eng)
        return eng

    monkeypatch.setattr(trial_mod, "build_engine", build)
    steps = jit.stats["steps"]
    r = run_trial(PAPER, "cyl:80", seed=0)
    assert jit.stats["steps"] == steps and len(calls) == r.steps


def test_the_mujoco_engine_runs_the_python_loop(compiled):
    pytest.importorskip("mujoco")
    steps = jit.stats["steps"]
    P = TrialProtocol(lift_cap=0.02, ramp_time=0.2, hold_max=0.05)
    run_trial(PAPER, "cyl:80", P, seed=0, engine="mujoco")
    assert jit.stats["steps"] == steps


def test_one_source_the_kernel_is_loop_steps_as_written(compiled):
    """The compiled kernel's module holds loop_steps' own source, and the Python loop runs its code object."""
    fn = jit.kernel()
    text = Path(inspect.getfile(fn.py_func)).read_text()
    assert inspect.getsource(step.loop_steps) in text
    for source in step_model(PAPER).sources.values():
        assert source in text  # the model's generated step functions, not copies written by hand
    bound = step.python_loop(step_model(PAPER).functions, {n: None for n in step.ENGINE_OPS})
    assert bound.__code__ is step.loop_steps.__code__
    assert not (Path(step.__file__).parent / "_loop_kernel.py").exists()


def test_compiled_model_functions_give_the_generated_doubles(compiled):
    """The kernel's numba-compiled step functions against tendon_model.scalar's, on random states."""
    module = sys.modules[jit.kernel().py_func.__module__]
    rng = np.random.default_rng(0)
    designs = [PAPER, FRICTION] + [GripperDesign.from_vector(x) for x in DESIGN_SPACE.sample(8, seed=4)]
    for d in designs:
        m, sm = scalar_model(d), step_model(d)
        t = sm.terms
        for _ in range(20):
            q = [float(v) for v in rng.uniform(-0.5, 2.5, 4)]
            dq = [float(v) for v in rng.normal(size=4)]
            T = [float(v) for v in rng.uniform(0, 100, 2)]
            assert module.actuation(*q, *T, t["actuation"]) == m.actuation(*q, *T)
            assert module.passive(*q, *dq, t["passive"]) == m.passive(*q, *dq)
            assert module.x_t(q[2], q[3], dq[0], t["x_t"]) == m.x_t(q[2], q[3], dq[0])
            if m.has_friction:
                got = module.actuation_friction(*q, *dq, 0.01, *T, t["actuation_friction"])
                assert got == m.actuation_friction(*q, *dq, 0.01, *T)


def test_enable_says_why_it_cannot(monkeypatch):
    before = dict(jit._state)
    monkeypatch.delenv("CRAWLERGRIP_JIT", raising=False)
    jit.enable(False)
    monkeypatch.setattr(jit, "available", lambda: "numba is not installed")
    try:
        with pytest.raises(RuntimeError, match="the compiled loop cannot run here: numba is not installed"):
            jit.enable(True)
        assert not jit.enabled()
    finally:
        jit._state.clear()
        jit._state.update(before)


def test_enable_sets_the_environment_for_worker_processes(compiled):
    import os

    assert os.environ["CRAWLERGRIP_JIT"] == "1"
    jit.enable(False)
    assert os.environ["CRAWLERGRIP_JIT"] == "0" and not jit.enabled()


def test_enable_compiles_the_one_kernel_trials_use(compiled):
    """enable() compiles before any trial (so forked workers inherit it), for the types trials pass."""
    fn = jit.kernel()
    assert len(fn.signatures) == 1
    run_trial(PAPER, "cyl:80", seed=0, trace=True)
    run_trials(PAPER, "box:50x10", TrialProtocol(fixed_tension=20.0, lift=False), seeds=[0, 1])
    assert len(fn.signatures) == 1  # no second compilation for the real arguments
