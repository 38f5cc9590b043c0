"""The simulated hand cannot do what the hardware cannot: joint ranges and the PP-palm contact.

The ranges are design constants (``theta_M_max`` = 150 deg, ``theta_I_max`` = 170 deg by
default). The old simulator let the MP flex to 210 deg (its stop at 7 pi/6), where finger 1's PP
lay along the palm, and a study's optimum relied on that fold (the best design of
studies/paper2000_summary.json on box:50x30, seed 0: theta_M1 = 203 deg, lift 1.66 m).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pymunk
import pytest

from planar_sim.hand import build_hand, guard_start
from planar_sim.objects import PAPER_OBJECTS
from planar_sim.protocol import TrialProtocol
from planar_sim.trial import run_trial
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.errors import CrawlergripError

ROOT = Path(__file__).resolve().parents[3]
OLD_BEST = GripperDesign.from_mm(
    **json.loads((ROOT / "studies" / "paper2000_summary.json").read_text())["best_params"]
)
TWO_DEG = math.radians(2.0)


def _limits(space: pymunk.Space, a: pymunk.Body, b: pymunk.Body) -> list[pymunk.RotaryLimitJoint]:
    return [c for c in space.constraints if isinstance(c, pymunk.RotaryLimitJoint) and c.a is a and c.b is b]


def test_range_stops_follow_the_design():
    d = GripperDesign.paper_optimum(theta_M_max=2.0, theta_I_max=2.8)
    space = pymunk.Space()
    hand = build_hand(space, d, TrialProtocol(), 0.2)
    aP1, aD1, aP2, aD2 = hand.alpha0
    (mp1,) = _limits(space, hand.palm, hand.pp1)
    (mp2,) = _limits(space, hand.palm, hand.pp2)
    (ip1,) = _limits(space, hand.pp1, hand.dp1)
    (ip2,) = _limits(space, hand.pp2, hand.dp2)
    # finger 1 flexes towards negative body angles, finger 2 towards positive ones
    assert (mp1.min, mp1.max) == pytest.approx((aP1 - 2.0, aP1))
    assert (mp2.min, mp2.max) == pytest.approx((aP2, aP2 + 2.0))
    assert ip1.min == pytest.approx(-2.8)  # alpha_D1 - alpha_P1 = -theta_I1 >= -theta_I_max
    assert ip2.max == pytest.approx(2.8)  # alpha_D2 - alpha_P2 = theta_I2 <= theta_I_max
    assert hand.mp_flex_max == 2.0 and hand.ip_flex_max == 2.8


def _guard_and_palm(hand, space: pymunk.Space):
    palm = next(s for s in space.shapes if s.body is hand.palm)
    guard = next(s for s in space.shapes if s.body is hand.pp1 and s.filter.mask == 1)
    return guard, palm


@pytest.mark.parametrize("theta_M_max_deg", [120.0, 150.0, 170.0])
def test_pp_guard_clears_the_palm_inside_the_range_and_meets_it_past_the_stop(theta_M_max_deg):
    """Geometry of the PP-palm contact: no overlap up to theta_M_max, overlap 3 degrees past it."""
    d = GripperDesign.paper_optimum(theta_M_max=math.radians(theta_M_max_deg))
    space = pymunk.Space()
    hand = build_hand(space, d, TrialProtocol(), 0.2)
    guard, palm = _guard_and_palm(hand, space)
    aP1 = hand.alpha0[0]
    mp = hand.palm.local_to_world((d.l_M * 1e3 / 2, 0.0))

    t = d.link_thickness * 1e3
    s_axis = np.linspace(guard.a.x, guard.b.x, 60)

    def depth_at(theta_M: float) -> float:
        """Gap between the guard capsule and the palm (mm, negative when they overlap)."""
        hand.pp1.angle = aP1 - theta_M
        hand.pp1.position = mp  # the PP's origin stays on the MP joint
        return min(
            palm.point_query(hand.pp1.local_to_world((float(x), 0.0))).distance - t / 2 for x in s_axis
        )

    for th in np.linspace(0.0, d.theta_M_max, 40):
        assert depth_at(float(th)) > 0.0, f"guard touches the palm at {math.degrees(th):.0f} deg"
    assert depth_at(d.theta_M_max + math.radians(3.0)) < 0.0


def test_guard_start_is_where_the_pp_would_reach_the_palm():
    d = GripperDesign.paper_optimum()
    # phi = 120 + 90 - 150 = 60 deg between the PP and the palm's inward direction at the stop;
    # the guard meets the palm 1 degree later: t / sin(59 deg)
    assert guard_start(d) == pytest.approx(d.link_thickness / math.sin(math.radians(59.0)))
    assert guard_start(d.replace(theta_M_max=d.theta_ofs + math.pi / 2)) == math.inf


def test_the_palm_stops_a_pp_whose_range_stop_is_removed():
    """Drive finger 1 hard into flexion with its MP range stop taken out: the PP guard meets the palm."""
    d = GripperDesign.paper_optimum()
    space = pymunk.Space()
    space.iterations = 20
    hand = build_hand(space, d, TrialProtocol(ground=False), 0.2)
    (mp1,) = _limits(space, hand.palm, hand.pp1)
    space.remove(mp1)
    (ip1,) = _limits(space, hand.pp1, hand.dp1)
    aP1 = hand.alpha0[0]
    for _ in range(2000):
        hand.pp1.torque = -2e8  # 0.2 N m of flexion (g mm^2/s^2), held
        space.step(1e-3)
    rest = aP1 - hand.pp1.angle
    assert ip1 in space.constraints
    # Without the palm contact the PP swung on to 198 deg, where it met finger 2's PP (measured
    # with the palm's joints switching off its contacts); the guard holds it 1 deg past the stop
    # (measured 151.6 deg), at rest.
    assert d.theta_M_max < rest < d.theta_M_max + math.radians(3.0)
    assert abs(hand.pp1.angular_velocity) < 0.01


def test_old_optimum_no_longer_folds_through_the_palm(tmp_path):
    """The study optimum's box:50x30 trial: finger 1 stays within its range, no PP crosses the palm."""
    P = TrialProtocol()
    r = run_trial(OLD_BEST, "box:50x30", P, seed=0, trace=True)
    assert r.valid, r.invalid_reason
    for name in ("theta_M1", "theta_M2"):
        lo, hi = r.joint_extremes[name]
        assert lo >= -TWO_DEG and hi <= OLD_BEST.theta_M_max + TWO_DEG, (name, lo, hi)
    for name in ("theta_I1", "theta_I2"):
        assert r.joint_extremes[name][1] <= OLD_BEST.theta_I_max + TWO_DEG
    # The traces agree with the per-step extremes (they are samples of the same angles).
    assert r.traces["theta_M1"].max() <= r.joint_extremes["theta_M1"][1] + 1e-12
    # No PP crosses the palm in any frame: every point of a PP axis beyond the guard's start lies
    # at least a link thickness (the two capsules' radii) from the palm's axis or outside its span.
    t = OLD_BEST.link_thickness
    half = OLD_BEST.l_M / 2
    s = np.linspace(guard_start(OLD_BEST), OLD_BEST.l_P, 20)
    th = OLD_BEST.theta_ofs
    for qM1, qM2 in zip(r.traces["theta_M1"], r.traces["theta_M2"], strict=True):
        for x0, alpha in ((half, th - math.pi / 2 - qM1), (-half, 1.5 * math.pi - th + qM2)):
            x = x0 + s * math.cos(alpha)
            y = s * math.sin(alpha)
            dist = np.hypot(np.clip(x, -half, half) - x, y)
            assert dist.min() >= t * 0.98, (
                f"PP crosses the palm at theta_M = {math.degrees(max(qM1, qM2)):.0f}"
            )
    path = r.filmstrip(tmp_path / "strip.png")
    assert path.stat().st_size > 10_000


@pytest.mark.slow
def test_mp_never_passes_its_stop_by_more_than_two_degrees_over_a_design_sample():
    """30 designs of a Sobol sample x the paper's 7 objects, seed 0, the whole default trial."""
    import warnings
    from concurrent.futures import ProcessPoolExecutor

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Sobol balance warning for n not a power of 2
        X = DESIGN_SPACE.sample(30, seed=3)
    jobs = [(tuple(x), o) for x in X for o in PAPER_OBJECTS]
    with ProcessPoolExecutor(2) as pool:
        results = [r for r in pool.map(_extremes, jobs, chunksize=7) if r is not None]
    # a few sampled hands open narrower than the 150 mm boxes; run_trial refuses those pairs
    assert len(results) >= 180
    worst_over = max(hi - m for ext, m, _ in results for name, (lo, hi) in ext.items() if "M" in name)
    worst_under = min(lo for ext, _, _ in results for name, (lo, hi) in ext.items() if "M" in name)
    assert worst_over <= TWO_DEG, math.degrees(worst_over)
    assert worst_under >= -TWO_DEG, math.degrees(worst_under)
    assert all(valid for _, _, valid in results)


def _extremes(job):
    x, obj = job
    d = GripperDesign.from_vector(x)
    try:
        r = run_trial(d, obj, TrialProtocol(), seed=0)
    except CrawlergripError:  # the object is wider than this hand opens
        return None
    return r.joint_extremes, d.theta_M_max, r.valid
