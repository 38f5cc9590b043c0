"""Contact sanity of both engines against Coulomb friction, in the trial's own worlds.

The worlds are the ones a trial runs in (``planar_sim.engines.build_engine`` of the paper
design over a box, so the contact pairs, frictions and solver settings are the
product's), driven through the engine contract: loads on the object's centre,
steps of ``protocol.dt``. Two checks, each with its reference from Coulomb's law
alone:

- a block on an incline of angle ``a`` holds while ``tan(a) < mu`` and slides with
  ``g (sin a - mu cos a)`` above it;
- a block pinched by the fingers holds a weight while it is below the friction
  limit ``mu (N_1 + N_2)`` of the measured normal forces (2 mu N for equal fingers)
  and drops it above.

MuJoCo's cases skip without the ``mujoco`` package.
"""

from __future__ import annotations

import math

import pytest

import planar_sim.trial as trial_mod
from planar_sim.engine import EngineSettings, MujocoSettings, PymunkSettings
from planar_sim.engines import build_engine
from planar_sim.objects import parse_object
from planar_sim.protocol import TrialProtocol
from planar_sim.trial import run_trial
from planar_sim.world import NEWTON
from tendon_model import statics
from tendon_model.design import GripperDesign

PAPER = GripperDesign.paper_optimum()
G = 9.81


@pytest.fixture(params=["pymunk", "mujoco"])
def settings(request) -> EngineSettings:
    """Each engine at its default settings (MuJoCo skipped without the mujoco package)."""
    if request.param == "mujoco":
        pytest.importorskip("mujoco")
        return MujocoSettings()
    return PymunkSettings()


def _incline(settings: EngineSettings, tan_ratio: float, duration: float = 0.3) -> tuple[float, float, float]:
    """Slide (mm) of a 50x10 box on the ground of the trial's world, tilted to ``tan(a) = tan_ratio*mu``.

    Gravity is off in the protocol and the object carries ``m g`` along the tilted vertical
    instead (``m g sin a`` along the ground, ``m g cos a`` into it): the ground is the incline.
    The hand hangs open and weightless 86 mm beside the box. Returns the slide after
    ``duration``, the slide expected from Coulomb's law (0 while it holds) and mu.
    """
    P = TrialProtocol(gravity=False)
    obj = parse_object("box:50x10")
    eng = build_engine(settings, PAPER, obj, P)
    mu = P.friction_ground * obj.friction
    a = math.atan(tan_ratio * mu)
    fx = obj.mass * G * math.sin(a) * NEWTON
    fy = -obj.mass * G * math.cos(a) * NEWTON
    jx, jy = eng.load_index("object", "fx"), eng.load_index("object", "fy")
    ix = eng.state_index("object", "x")
    x0 = eng.state[ix]
    n = int(round(duration / P.dt))
    for _ in range(n):
        eng.load[jx] = fx
        eng.load[jy] = fy
        eng.step()
    acc = G * (math.sin(a) - mu * math.cos(a))
    expected = 0.5 * max(acc, 0.0) * (n * P.dt) ** 2 * 1e3
    return eng.state[ix] - x0, expected, mu


@pytest.mark.parametrize("tan_ratio", [0.5, 0.95])
def test_block_on_an_incline_below_the_friction_angle_holds(settings, tan_ratio):
    """Below tan(a) = mu the block stays. Bound 0.05 mm over 0.3 s: the soft contacts' creep
    (MuJoCo 0.002-0.015 mm, Pymunk 0.0005 mm measured), well under the 4-10 mm a block slides in
    the same time just above the angle."""
    slide, expected, _ = _incline(settings, tan_ratio)
    assert expected == 0.0
    assert abs(slide) < 0.05


@pytest.mark.parametrize("tan_ratio", [1.05, 1.2])
def test_block_on_an_incline_above_the_friction_angle_slides_at_the_coulomb_rate(settings, tan_ratio):
    """Above tan(a) = mu the block slides down with g (sin a - mu cos a): 9.7 and 37.9 mm in 0.3 s.
    Tolerance 5% (measured 0.05-1.5%: the start from rest into the soft contact)."""
    slide, expected, _ = _incline(settings, tan_ratio)
    assert expected > 5.0
    assert slide == pytest.approx(expected, rel=0.05)


def _weighted(monkeypatch, weight: float, t_on: float, rec: list) -> None:
    """The trials' engines get a weight (N, downwards) on the object from ``t_on`` (s) of the trial.

    The trial loop writes the object's load only in the lift, so the weight set here before each
    step stays as it is. Every 10 steps from ``t_on`` on it records ``(t, object y in mm, summed
    normal force of the fingers on the object in N)``.
    """

    def build(settings, design, obj, protocol):
        eng = build_engine(settings, design, obj, protocol)
        j = eng.load_index("object", "fy")
        iy = eng.state_index("object", "y")
        plain = eng.step
        count = [0]

        def step() -> None:
            count[0] += 1
            t = count[0] * protocol.dt
            if t >= t_on:
                eng.load[j] = -weight * NEWTON
            plain()
            if t >= t_on and count[0] % 10 == 0:
                rec.append((t, eng.state[iy], sum(eng.contacts()[1].values())))

        eng.step = step
        return eng

    monkeypatch.setattr(trial_mod, "build_engine", build)


#: How long the weight hangs in the pinch, s; the creep allowed while it holds, mm/s.
HANG = 0.4
#: A trial keeps an object "held" while it stays within hold_margin (10 mm) over the longest
#: lift, lift_cap / lift_speed = 6 s: a steady creep above 10/6 mm/s would drop a held object.
CREEP = TrialProtocol().hold_margin / (TrialProtocol().lift_cap / TrialProtocol().lift_speed) * 1e3


def _pinch(monkeypatch, settings: EngineSettings, ratio: float) -> tuple[list, float, float]:
    """The 150x30 box pinched at a fixed 12 N (mode a), no gravity and no ground, frictions 0.5
    on the finger and the belt; after 0.9 s a weight of ``ratio * 2 mu N`` (N the statics'
    parallel-grasp force per finger, 3.96 N) pulls it down for :data:`HANG` s."""
    mu, T_m, t_on = 0.5, 12.0, 0.9
    P = TrialProtocol(
        lift=False,
        gravity=False,
        ground=False,
        fixed_tension=T_m,
        ramp_time=0.5,
        hold_max=t_on - 0.5 + HANG,
        settle_speed=1e-9,
        friction_finger=mu,
        friction_belt=mu,
    )
    ref = statics.parallel_grasp(PAPER, 0.150, T_m, crawler="free")
    weight = ratio * 2 * mu * float(ref.force_finger1)
    rec: list = []
    _weighted(monkeypatch, weight, t_on, rec)
    r = run_trial(PAPER, "box:150x30", P, engine=settings)
    assert r.valid, r.invalid_reason
    return rec, weight, mu


def test_pinch_holds_a_weight_below_its_friction_limit(monkeypatch, settings):
    """A weight 0.8 of 2 mu N: the friction limit of the normal forces measured under it is above
    the weight (it presses the DPs harder through the linkage: measured 1.38-1.42x), and the box
    stays: after settling into the load it creeps less than :data:`CREEP`."""
    rec, weight, mu = _pinch(monkeypatch, settings, 0.8)
    early = [n for t, _, n in rec if t < 0.93]
    assert mu * sum(early) / len(early) > 1.05 * weight
    late = [(t, y) for t, y, _ in rec if t >= 1.1]
    creep = abs(late[-1][1] - late[0][1]) / (late[-1][0] - late[0][0])
    assert creep < CREEP
    assert abs(rec[-1][1] - rec[0][1]) < 2.0


def test_pinch_drops_a_weight_above_its_friction_limit(monkeypatch, settings):
    """A weight 1.5 of 2 mu N, above the friction limit of the normal forces measured as it starts
    to pull (0.74x the weight in Pymunk, 0.88x in MuJoCo): the box slides out of the pinch, past
    the trial's 25 mm fall margin within the 0.4 s."""
    rec, weight, mu = _pinch(monkeypatch, settings, 1.5)
    early = [n for t, _, n in rec if t < 0.93]
    assert mu * sum(early) / len(early) < 0.95 * weight
    assert rec[0][1] - rec[-1][1] > TrialProtocol().fall_margin * 1e3


def test_pinch_at_the_friction_limit_follows_the_measured_normal_forces(monkeypatch, settings):
    """Between the two: at 1.05 of 2 mu N the weight's own push on the DPs raises the limit above
    it (measured 1.09x in Pymunk, 1.12x in MuJoCo), so Coulomb says hold, and the box must. MuJoCo with
    the no-slip post-solve off let it fall here (and creep 2.7 mm/s at 0.8): the reason it is on."""
    rec, weight, mu = _pinch(monkeypatch, settings, 1.05)
    early = [n for t, _, n in rec if t < 0.93]
    limit = mu * sum(early) / len(early)
    assert limit > 1.03 * weight
    late = [(t, y) for t, y, _ in rec if t >= 1.1]
    creep = abs(late[-1][1] - late[0][1]) / (late[-1][0] - late[0][0])
    assert creep < CREEP
