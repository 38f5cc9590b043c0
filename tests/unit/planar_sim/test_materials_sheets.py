"""Materials, the ``@material`` spec syntax and flexible sheets against Euler-Bernoulli beams."""

from __future__ import annotations

import json

import pymunk
import pytest

from planar_sim import run_trial
from planar_sim.objects import (
    PROTOTYPE_EXPERIMENTS,
    ObjectSpec,
    cantilever_tip_deflection,
    contact_frictions,
    parse_object,
    scenario_objects,
    sheet_chain,
)
from planar_sim.protocol import TrialProtocol
from planar_sim.result import TrialResult
from planar_sim.world import MM, NEWTON, build_sheet_chain, build_world
from tendon_model.errors import CrawlergripError, ProtocolError, UnknownKeyError
from tendon_model.materials import MATERIALS


def test_default_material_keeps_the_old_values():
    # SPEC "Values the paper does not give": 500 kg/m^3, belt 1.0, fingers 0.5, ground 0.5.
    d = MATERIALS["default"]
    assert (d.density, d.mu_belt, d.mu_finger, d.mu_ground, d.youngs_modulus) == (500.0, 1.0, 0.5, 0.5, None)
    o = parse_object("box:50x10")
    assert o.material == "default" and o.density == 500.0 and o.spec() == "box:50x10"
    assert "material" not in o.to_dict()  # recorded as in 0.3, so old fingerprints hold
    assert contact_frictions(o, TrialProtocol()) == {"belt": 1.0, "finger": 0.5, "ground": 0.5}


def test_every_material_has_values_and_sources():
    for name, m in MATERIALS.items():
        assert m.name == name and m.density > 0
        assert m.description, name
        if name != "default":
            assert m.youngs_modulus and m.youngs_modulus > 0
            assert "(" in m.description  # each value is followed by its range and source


@pytest.mark.parametrize(
    "spec",
    [
        "box:150x3@rubber",
        "cyl:40@steel",
        "poly:0,0;30,0;15,20@wood",
        "sheet:150x3@rubber",
        "sheet:120x2/9@rubber",
    ],
)
def test_material_round_trips_through_spec_dict_and_result(spec):
    o = parse_object(spec)
    assert parse_object(o.spec()) == o
    assert ObjectSpec.from_dict(json.loads(json.dumps(o.to_dict()))) == o
    m = MATERIALS[spec.split("@")[1]]
    assert o.density == m.density and o.to_dict()["material"]["name"] == m.name
    r = run_trial("paper", o, TrialProtocol(lift=False, ramp_time=0.05, hold_max=0.0), seed=0)
    back = TrialResult.from_dict(json.loads(r.to_json()))
    assert ObjectSpec.from_dict(back.object) == o


def test_material_frictions_reach_the_pymunk_shapes():
    o = parse_object("box:100x10@steel")
    w = build_world(__import__("tendon_model").GripperDesign.paper_optimum(), o, TrialProtocol())
    m = MATERIALS["steel"]
    pairs = contact_frictions(o, TrialProtocol())
    assert pairs["belt"] == pytest.approx(m.mu_belt) and pairs["finger"] == pytest.approx(m.mu_finger)
    belt = [s for s, n in w.hand.shape_link.items() if n == "belt"][0]
    dp1 = [s for s, n in w.hand.shape_link.items() if n == "DP1"][0]
    assert belt.friction * w.shape.friction == pytest.approx(m.mu_belt)
    assert dp1.friction * w.shape.friction == pytest.approx(m.mu_finger)
    assert w.ground.friction * w.shape.friction == pytest.approx(m.mu_ground)


def test_unknown_material_lists_the_valid_ones():
    with pytest.raises(UnknownKeyError, match="unknown material 'rubbr'; valid: default, rubber"):
        parse_object("box:100x3@rubbr")
    with pytest.raises(CrawlergripError, match="must follow '@'"):
        parse_object("box:100x3@")
    with pytest.raises(CrawlergripError, match="needs a material with a Young's modulus"):
        parse_object("sheet:100x3")
    with pytest.raises(ProtocolError, match="segments"):
        parse_object("sheet:100x3/4@rubber")
    with pytest.raises(ProtocolError, match="segments"):
        ObjectSpec("box", 0.1, 0.01, segments=3)


def test_cli_did_you_mean_for_a_material(tmp_path):
    import subprocess
    import sys

    p = subprocess.run(
        [sys.executable, "-m", "analysis", "simulate", "--object", "box:100x3@rubbr"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert p.returncode == 2 and "did you mean rubber?" in p.stderr and p.stderr.count("\n") == 1


def test_prototype_set_expands_and_parses():
    specs = scenario_objects("prototype")
    assert specs == [e.spec for e in PROTOTYPE_EXPERIMENTS] and len(specs) == 4
    assert (
        scenario_objects("paper,cyl:40@steel")[-1] == "cyl:40@steel" and len(scenario_objects("paper")) == 7
    )
    for s in specs:
        parse_object(s)


# --- sheets against Euler-Bernoulli -----------------------------------------------------------


def _clamped_tip(obj: ObjectSpec, tip_load: float, g: float, T: float = 3.0) -> float:
    """Simulated static tip deflection (m) of ``obj`` clamped at the middle of its first segment."""
    P = TrialProtocol()
    space = pymunk.Space()
    space.iterations = P.iterations
    space.gravity = (0.0, -g * MM)
    space.damping = 0.05  # global viscous damping: settles the chain, leaves the statics alone
    bodies, _ = build_sheet_chain(space, obj, P, x0=obj.width / 2, y0=0.0)
    bodies[0].body_type = pymunk.Body.KINEMATIC  # the clamp
    half = sheet_chain(obj).segment_length * MM / 2
    for _ in range(int(T / P.physics_dt)):
        if tip_load:
            bodies[-1].apply_force_at_local_point((0.0, -tip_load * NEWTON), (half, 0.0))
        space.step(P.physics_dt)
    return -bodies[-1].local_to_world((half, 0.0)).y / MM


def _chain_tip(obj: ObjectSpec, tip_load: float, g: float) -> float:
    """Small-deflection tip deflection of the discrete chain itself (rigid segments, springs k), m.

    Joint j sits at x_j = j*l from the sheet's left end; each turns by M_j / k, M_j the moment of
    the load beyond it; the tip (x = L) drops by sum (M_j / k) (L - x_j).
    """
    ch = sheet_chain(obj)
    n, ell, k = ch.segments, ch.segment_length, ch.joint_stiffness
    L = n * ell
    w = ch.segment_mass * g
    d = 0.0
    for j in range(1, n):
        xj = j * ell
        M = tip_load * (L - xj) + sum(w * ((i + 0.5) * ell - xj) for i in range(j, n))
        d += M / k * (L - xj)
    return d


def _free_length(obj: ObjectSpec) -> float:
    return obj.width - sheet_chain(obj).segment_length / 2  # the clamp: middle of segment 0


SHEET = "sheet:150x3@rubber"  # the prototype's sheet; its default chain has 15 segments


@pytest.mark.parametrize(("tip_load", "g"), [(0.0, 0.0981), (0.01, 0.0)])
def test_clamped_sheet_matches_euler_bernoulli_at_the_default_count(tip_load, g):
    # Own weight at g/100 and a 10 mN tip load: tip deflections of 2 and 11 mm on a 145 mm free
    # length, inside the small-deflection range of the linear theory.
    o = parse_object(SHEET)
    assert o.segments == 15
    sim = _clamped_tip(o, tip_load, g)
    eb = cantilever_tip_deflection(o, _free_length(o), tip_load, g)
    assert sim == pytest.approx(eb, rel=0.05)


def test_sheet_chain_converges_in_the_segment_count():
    # The chain's own statics tend to Euler-Bernoulli as the midpoint rule does (error ~ 1/(4 N^2)
    # for the tip load), and the simulated chain follows its statics at every count.
    base = parse_object(SHEET)
    errs = []
    for n in (3, 5, 9, 15):
        o = base.with_(segments=n)
        eb = cantilever_tip_deflection(o, _free_length(o), 0.01, 0.0)
        chain = _chain_tip(o, 0.01, 0.0)
        errs.append(abs(chain / eb - 1))
        assert abs(chain / eb - 1) == pytest.approx(1 / (4 * n * n - 4 * n + 1), rel=1e-6)
        assert _clamped_tip(o, 0.01, 0.0) == pytest.approx(chain, rel=0.03)
    assert errs == sorted(errs, reverse=True) and errs[-1] < 0.002


def test_too_stiff_a_chain_is_refused_with_a_hint():
    with pytest.raises(CrawlergripError, match="too stiff for the time step.*segments or fewer"):
        build_sheet_chain(pymunk.Space(), parse_object("sheet:150x3/41@rubber"), TrialProtocol())


def test_a_whole_trial_runs_with_a_sheet_and_its_pose_is_the_middle_segment():
    o = parse_object(SHEET)
    w = build_world(__import__("tendon_model").GripperDesign.paper_optimum(), o, TrialProtocol())
    assert len(w.bodies) == 15 and w.body is w.bodies[7] and w.body.position.x == pytest.approx(0.0, abs=1e-9)
    r = run_trial("paper", o, seed=0)
    assert r.outcome in ("pinch", "power", "dropped", "ejected") and r.invalid_reason == ""
    assert r.object["segments"] == 15 and r.object["material"]["name"] == "rubber"
    assert r.fingerprint() == run_trial("paper", o, seed=0).fingerprint()
