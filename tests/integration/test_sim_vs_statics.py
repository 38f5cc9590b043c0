"""Both simulators' engines against the quasi-static model (:mod:`tendon_model.statics`).

Every reference number comes from the statics (an equilibrium of the same
compiled torques with the stops as exact constraints, solved independently of
either engine). Tolerances say what separates the two: the simulator's finite
solver iterations and joint slack, the belt's 5 g regularising mass, and a
settling that is exponential but cut after a finite hold. They were set for
Pymunk and are the same for MuJoCo (``engine="mujoco"``, its default
:class:`~planar_sim.engine.MujocoSettings`): every test runs once per engine,
and the MuJoCo cases skip where the ``mujoco`` package is not installed.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from planar_sim.protocol import TrialProtocol
from planar_sim.trial import run_trial
from tendon_model import statics
from tendon_model.design import GripperDesign
from tendon_model.kinematics import finger_points

# whole trials checked against the statics: minutes of simulation (the second, slow, test step)
pytestmark = pytest.mark.slow

PAPER = GripperDesign.paper_optimum()

#: The hand alone in space: no gravity, no ground, palm held still, object fixed in place.
BARE = TrialProtocol(lift=False, gravity=False, ground=False, palm_feedback=False, static_object=True)


ENGINES = ("pymunk", "mujoco")


def _need(engine: str) -> str:
    if engine == "mujoco":
        pytest.importorskip("mujoco")
    return engine


@pytest.fixture(params=ENGINES)
def engine(request) -> str:
    """Each engine in turn (MuJoCo skipped without the mujoco package)."""
    return _need(request.param)


def _last(r, name: str) -> float:
    return float(r.traces[name][-1])


@pytest.mark.parametrize("T_m", [2.0, 4.0, 5.0])
def test_free_closing_joint_angles_match_statics(T_m, engine):
    """Fixed tension, nothing touched: the settled joint angles are the statics equilibrium.

    The tensions lie on the statics' parallel path (the stopper holds, the fingers have not met:
    they meet at 6.6 N for the paper design). A small 8 mm cylinder at the centre is never reached
    (checked: no contact). Tolerance 1 degree on theta_M (the residual motion after a 2 s hold with
    K'' = 0.002 N m s/rad), 0.5 degree on the DP's deviation from parallel (stopper joint slack).
    """
    P = BARE.replace(fixed_tension=T_m, ramp_time=1.5, hold_max=1.0, settle_speed=0.005, settle_time=0.1)
    r = run_trial(PAPER, "cyl:8", P, trace=True, engine=engine)
    ref = statics.free_closing(PAPER, T_m)
    assert r.valid and r.contacts == []
    assert bool(ref.converged[0]) and ref.phase[0] in ("parallel", "stops")
    qM_ref = float(ref.q[0, 0])
    for m, i in (("theta_M1", "theta_I1"), ("theta_M2", "theta_I2")):
        assert math.degrees(_last(r, m)) == pytest.approx(math.degrees(qM_ref), abs=1.0)
        dev = _last(r, m) + _last(r, i) - PAPER.theta_ofs
        assert abs(math.degrees(dev)) < 0.5


@pytest.mark.parametrize("T_m", [8.0, 12.0])
def test_pinch_of_a_fixed_block_matches_the_parallel_grasp_force(T_m, engine):
    """A fixed 150 mm block, fixed tension in mode (a): each finger's normal force is the statics'
    centred parallel-grasp force (the block cannot slide, so no balanced pair). Finger 2 touches the
    block with its DP and its belt (summed). Contacts are frictionless: the statics' force is the normal
    force of a frictionless pinch, and with friction the tangential forces on a fixed block are
    statically indeterminate (they shifted the normal forces by 36% in a trial). Tolerance 2%: the belt
    stands 0.3 mm proud, and a resting contact's impulse carries the solver's residual."""
    P = BARE.replace(
        fixed_tension=T_m,
        ramp_time=1.0,
        hold_max=1.0,
        palm_feedback=True,
        friction_finger=0.0,
        friction_belt=0.0,
    )
    r = run_trial(PAPER, "box:150x30", P, trace=True, engine=engine)
    ref = statics.parallel_grasp(PAPER, 0.150, T_m, crawler="free")
    assert r.valid and bool(ref.feasible) and bool(ref.stopper_holds)
    f = r.contact_forces
    f1 = f.get("DP1", 0.0)
    f2 = f.get("DP2", 0.0) + f.get("belt", 0.0)
    assert f1 == pytest.approx(float(ref.force_finger1), rel=0.02)
    assert f2 == pytest.approx(float(ref.force_finger2), rel=0.02)
    for m, i in (("theta_M1", "theta_I1"), ("theta_M2", "theta_I2")):
        assert abs(math.degrees(_last(r, m) + _last(r, i) - PAPER.theta_ofs)) < 0.5


@pytest.mark.parametrize("width_mm", [20, 50, 100, 150])
def test_pinch_force_at_full_tension_matches_the_parallel_grasp_over_widths(width_mm, engine):
    """The same frictionless pinch of a fixed block at T_max = 100 N (mode c, the slider on its end
    stop) over the paper's width range, 20-150 mm: each finger's normal force is the statics'
    centred parallel-grasp force (47.5, 46.5, 47.4, 52.2 N for the paper design) within the same 2%
    as above (measured 0.01-0.15% in both engines), the DPs parallel within 0.5 degree."""
    T_m = PAPER.T_max
    P = BARE.replace(
        fixed_tension=T_m,
        ramp_time=1.0,
        hold_max=1.0,
        palm_feedback=True,
        friction_finger=0.0,
        friction_belt=0.0,
    )
    r = run_trial(PAPER, f"box:{width_mm}x30", P, trace=True, engine=engine)
    ref = statics.parallel_grasp(PAPER, width_mm * 1e-3, T_m, crawler="free")
    assert r.valid and bool(ref.feasible) and bool(ref.stopper_holds)
    assert "c" in r.mode_times
    f = r.contact_forces
    assert f.get("DP1", 0.0) == pytest.approx(float(ref.force_finger1), rel=0.02)
    assert f.get("DP2", 0.0) + f.get("belt", 0.0) == pytest.approx(float(ref.force_finger2), rel=0.02)
    for m, i in (("theta_M1", "theta_I1"), ("theta_M2", "theta_I2")):
        assert abs(math.degrees(_last(r, m) + _last(r, i) - PAPER.theta_ofs)) < 0.5


def _ramp_switches(r) -> tuple[float, float]:
    rate = PAPER.T_max / TrialProtocol().ramp_time
    mt = r.mode_times
    return rate * mt.get("b", math.inf), rate * mt.get("c", math.inf)


def _statics_switch(curve, mode: str) -> float:
    idx = np.flatnonzero(curve.mode == mode)
    return float(curve.T_m[idx[0]]) if idx.size else math.inf


def test_free_crawler_slider_follows_statics(engine):
    """Closing in the air on the tension ramp with an unloaded belt (frictionless, so whatever it
    touches once the fingers meet cannot hold it): the slider position follows the statics'
    free-crawler mode curve, which leaves its rest at T_pt and reaches its end at T_pt + k_s*x_max.
    Tolerances: 0.3 mm over mode (b) away from the switches, 1.5 N on the b -> c switch (15 ms of
    the 100 N/s ramp, the lag of the 5 g belt) and 1 mm everywhere: when the DPs meet (about 13 N)
    the impact briefly pulls the tendon end (the 5 g belt lags), a transient the statics has not.
    The tips close on the fixed 8 mm cylinder below their arc centres, so this also checks that a
    normal force on the belt's tip arc does not drive the belt (in MuJoCo it did, by its component
    along the DP, while the arc moved with the belt along the DP: 6.8 mm off the curve, the switch
    at 67 N; docs/simulation.md, "Two engines: MuJoCo's settings")."""
    P = BARE.replace(palm_feedback=True, friction_belt=0.0)
    r = run_trial(PAPER, "cyl:8", P, trace=True, engine=engine)
    assert r.valid
    tr = r.traces
    T = tr["T_m"]
    ref = statics.mode_curve(PAPER, T, crawler="free")
    T_b, T_c = statics.free_switch_tensions(statics.closing.as_paired(PAPER)[0])
    T_b, T_c = float(T_b[0]), float(T_c[0])
    assert T_b == pytest.approx(PAPER.T_pt, rel=1e-6) and T_c > T_b
    err = np.abs(tr["x_s"] - ref.x_s)
    mid = (T > T_b + 4.0) & (T < T_c - 4.0)
    assert mid.sum() > 20
    assert err[mid].max() < 0.3e-3
    assert err.max() < 1e-3
    assert _ramp_switches(r)[1] == pytest.approx(T_c, abs=1.5)
    assert r.slider_travel == pytest.approx(PAPER.x_max, rel=1e-6)


def test_blocked_crawler_switches_where_statics_says(engine):
    """Belt locked to its finger: the slider follows finger 2's posture. The statics' blocked-crawler
    mode curve says where (if anywhere within T_max) it leaves its rest and reaches its end; the
    simulator agrees within 2 N on the same ramp, or both never switch."""
    P = BARE.replace(palm_feedback=True, crawler_blocked=True)
    r = run_trial(PAPER, "cyl:8", P, engine=engine)
    assert r.valid and r.crawler_travel == 0.0
    T = np.linspace(0.0, PAPER.T_max, 401)
    curve = statics.mode_curve(PAPER, T, crawler="blocked", theta_c=0.0)
    sim_b, sim_c = _ramp_switches(r)
    for sim, ref in ((sim_b, _statics_switch(curve, "b")), (sim_c, _statics_switch(curve, "c"))):
        if math.isinf(ref):
            assert math.isinf(sim)
        else:
            assert sim == pytest.approx(ref, abs=2.0)


def test_block_is_drawn_towards_the_palm_in_mode_b(engine):
    """A loose 150x30 block pinched in mode (a); in mode (b) the belt draws its side along finger 2
    towards the palm (the block turns clockwise, sliding on finger 1). The rise of the block's left
    side relative to finger 2's fingertip over mode (b) equals the slider's advance (= the belt's
    advance on the finger, the posture being still) within 25%: the belt contact on the tip arc moves
    along the DP axis only (docs/simulation.md). Gravity off: under gravity at the default frictions
    the belt slips on this block (docs/simulation.md, "Draw-in")."""
    P = TrialProtocol(lift=False, gravity=False)
    r = run_trial(PAPER, "box:150x30", P, trace=True, engine=engine)
    assert r.valid
    tr = r.traces
    idx = np.flatnonzero(tr["mode"] == "b")
    assert idx.size > 10
    i0, i1 = idx[0], idx[-1]

    def tip2_y(i: int) -> float:
        q = np.array([tr["theta_M1"][i], tr["theta_I1"][i], tr["theta_M2"][i], tr["theta_I2"][i], 0.0])
        return float(finger_points(PAPER, q, float(tr["y_palm"][i])).tip2[1])

    def side_y(i: int) -> float:
        return float(tr["obj_y"][i] - 0.075 * math.sin(tr["obj_angle"][i]))

    rise = (side_y(i1) - tip2_y(i1)) - (side_y(i0) - tip2_y(i0))
    belt = tr["x_s"][i1] - tr["x_s"][i0]
    assert belt > 5e-3, "the slider (and with it the belt) advances in mode b"
    assert rise == pytest.approx(belt, rel=0.25)


_REACH_VARIANTS = {
    "paper": {},
    "l_D40": {"l_D": 0.04},
    "l_D60": {"l_D": 0.06},
    "k_s1.5_x50": {"k_s": 1500.0, "x_max": 0.05},
    "k_s1_x50": {"k_s": 1000.0, "x_max": 0.05},
    "k_s1_x75": {"k_s": 1000.0, "x_max": 0.075},
}


@pytest.mark.parametrize("name", list(_REACH_VARIANTS))
def test_power_grasp_of_the_wide_box_needs_the_statics_reach(name, engine):
    """Reference: statics.box_reach (the draw-in the crawler gives against what a PP needs).

    It is a necessary condition, not a sufficient one, so the check is one way: no simulated power
    grasp of the 150x30 box where the statics says the crawler cannot reach a PP. (k_s 1 N/mm with
    x_max 50 mm is reachable by 4.7 mm in the statics and still a pinch in the simulation: the box
    turns 25 degrees while it is drawn, and rises 37 of the 50 mm.)
    """
    design = dataclasses.replace(PAPER, **_REACH_VARIANTS[name])
    reach = statics.box_reach(design, boxes=[(0.15, 0.03)])
    outcomes = [run_trial(design, "box:150x30", seed=s, engine=engine).outcome for s in (0, 1)]
    assert "invalid" not in outcomes
    if not reach.reachable[0]:
        assert "power" not in outcomes, (reach.rise_needed[0], reach.travel[0], outcomes)


@pytest.mark.parametrize(
    ("engine_name", "name"),
    [
        pytest.param(
            "pymunk",
            "l_D40",
            marks=pytest.mark.xfail(
                strict=True,
                reason="knife-edge at the 0.2 defaults: the box ends against PP2 (power) with contact "
                "correction 0.0015787 per step and against DP2 (pinch, lift 0.26-0.37 m) with 0.00158, "
                "in all of seeds 0-3; the outcome class, not the physics, flips (docs/simulation.md); "
                "still no power grasp at 0.3's 20 iterations",
            ),
        ),
        ("pymunk", "k_s1_x75"),
        ("mujoco", "l_D40"),
        ("mujoco", "k_s1_x75"),
    ],
)
def test_reachable_variants_do_reach_a_power_grasp(engine_name, name):
    """The other direction where it holds: both variants the statics calls reachable by a margin
    (l_D 40 mm: needs 9 mm of 15; k_s 1 N/mm, x_max 75 mm: needs 43 of 48) end in a power grasp
    (measured in seeds 0-3; checked here on seeds 0-1). Pymunk's l_D 40 mm case is a known
    knife-edge (xfail); MuJoCo's is not marked, it ends against PP2 in both seeds."""
    engine = _need(engine_name)
    design = dataclasses.replace(PAPER, **_REACH_VARIANTS[name])
    assert statics.box_reach(design, boxes=[(0.15, 0.03)]).reachable[0]
    outcomes = [run_trial(design, "box:150x30", seed=s, engine=engine).outcome for s in (0, 1)]
    assert outcomes == ["power", "power"]
