"""The compiled trial loop (planar_sim.jit): the same trials bit for bit, and only where it applies."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planar_sim import jit, run_trial, run_trials
from planar_sim.objects import parse_object
from planar_sim.protocol import TrialProtocol
from planar_sim.world import BodyBatch, build_world
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.scalar import scalar_model

pytest.importorskip("numba")
pytestmark = pytest.mark.skipif(bool(jit.available()), reason=jit.available() or "available")

PAPER = GripperDesign.paper_optimum()


@pytest.fixture
def compiled(monkeypatch):
    """Trials in the test body use the compiled loop; afterwards it and the environment are as before."""
    before = jit.enabled()
    monkeypatch.delenv("CRAWLERGRIP_JIT", raising=False)  # enable() sets it; restored after the test
    jit.enable(True)
    yield
    jit.enable(before)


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
    a = run_trial(design, obj, **kw)
    jit.enable(True)
    steps = jit.stats["steps"]
    b = run_trial(design, obj, **kw)
    return a, b, jit.stats["steps"] - steps


@pytest.mark.parametrize(
    ("design", "obj"),
    [
        (PAPER, "box:50x10"),
        (PAPER, "box:150x30"),
        (GripperDesign.from_vector(DESIGN_SPACE.sample(4, seed=1)[0]), "box:50x30"),  # a power grasp
        (GripperDesign.from_vector(DESIGN_SPACE.sample(4, seed=1)[2]), "cyl:8"),  # ejected
        (GripperDesign.from_vector(DESIGN_SPACE.sample(4, seed=1)[0]), "box:150x10"),  # dropped in the lift
    ],
)
def test_compiled_loop_gives_the_python_loops_trial_bit_for_bit(compiled, design, obj):
    a, b, steps = _python_then_compiled(design, obj, seed=3, trace=True)
    assert steps == _steps_compiled(a)  # or the test would prove nothing
    _assert_same(a, b)


def _steps_compiled(r) -> int:
    """The steps the kernel makes: all but each check_every-th, the hold's last, a capped lift's last."""
    P = TrialProtocol()
    n_closing = round(r.closing_time / P.dt)  # ramp and hold
    python_steps = {k for k in range(r.steps) if (k + 1) % P.check_every == 0} | {n_closing - 1}
    if r.ended_by == "cap":
        python_steps.add(r.steps - 1)
    return r.steps - len(python_steps)


@pytest.mark.parametrize(
    "change", [dict(static_object=True), dict(ground=False), dict(disturbance="inertial"), dict(lift=False)]
)
def test_protocol_variants_it_covers_give_the_same_trials(compiled, change):
    P = TrialProtocol(**change)
    a, b, steps = _python_then_compiled(PAPER, "box:150x30", seed=1, protocol=P, trace=True)
    assert steps == _steps_compiled(a) > 0
    _assert_same(a, b)


def test_branched_lifts_compiled_are_the_same(compiled):
    jit.enable(False)
    plain = run_trials(PAPER, "cyl:80", seeds=[0, 1, 2])
    jit.enable(True)
    steps = jit.stats["steps"]
    fast = run_trials(PAPER, "cyl:80", seeds=[0, 1, 2])
    assert jit.stats["steps"] > steps
    for a, b in zip(plain, fast, strict=True):
        _assert_same(a, b)


@pytest.mark.parametrize(
    ("change", "why"),
    [
        (dict(crawler_blocked=True), "a blocked crawler"),
        (dict(substeps=4), "substeps != 2"),
        (dict(fixed_tension=30.0), "a fixed tension"),
    ],
)
def test_configurations_it_does_not_cover_run_in_python(compiled, change, why):
    P = TrialProtocol(**change)
    a, b, steps = _python_then_compiled(PAPER, "box:150x30", seed=0, protocol=P)
    assert steps == 0
    _assert_same(a, b)
    w = build_world(PAPER, parse_object("box:150x30"), P)
    h = w.hand
    batch = BodyBatch(w.space, (h.pp1, h.dp1, h.pp2, h.dp2, h.belt, h.palm, w.body))
    belt = ((0.0,) * 3, (0.0,) * 4, (0.0,) * 4, (0.0,) * 4)
    kernel, reason = jit.loop_kernel(PAPER, P, scalar_model(PAPER), batch, w, (0.0,) * 18, belt)
    assert kernel is None and why in reason


def test_a_friction_design_runs_in_python(compiled):
    d = PAPER.replace(mu_t=0.1)
    a, b, steps = _python_then_compiled(d, "cyl:80", seed=0)
    assert steps == 0
    _assert_same(a, b)


def test_compiled_model_functions_match_the_generated_ones():
    designs = [PAPER] + [GripperDesign.from_vector(x) for x in DESIGN_SPACE.sample(16, seed=4, method="lhs")]
    jit.model_matches.cache_clear()
    assert all(jit.model_matches(d, n=50) for d in designs)


def test_enable_says_why_it_cannot(monkeypatch):
    before = jit.enabled()
    monkeypatch.delenv("CRAWLERGRIP_JIT", raising=False)
    jit.enable(False)
    monkeypatch.setattr(jit, "available", lambda: "numba is not installed")
    try:
        with pytest.raises(RuntimeError, match="the compiled loop cannot run here: numba is not installed"):
            jit.enable(True)
        assert not jit.enabled()
    finally:
        monkeypatch.setattr(jit, "available", lambda: "")
        jit.enable(before)


def test_enable_sets_the_environment_for_worker_processes(compiled):
    import os

    assert os.environ["CRAWLERGRIP_JIT"] == "1"
    jit.enable(False)
    assert os.environ["CRAWLERGRIP_JIT"] == "0" and not jit.enabled()


def test_enable_compiles_the_one_kernel_trials_use(compiled):
    """enable() compiles before any trial (so forked workers inherit it), for the types trials pass."""
    rk = jit._kernel()
    assert len(rk.loop_steps.signatures) == 1
    run_trial(PAPER, "cyl:80", seed=0)
    assert len(rk.loop_steps.signatures) == 1  # no second compilation for the real arguments
