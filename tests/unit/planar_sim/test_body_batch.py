"""BodyBatch: one-call reads and writes of the bodies give the values of Pymunk's properties."""

from __future__ import annotations

import pymunk
import pytest

import planar_sim.trial as trial_mod
import planar_sim.world as world_mod
from planar_sim.objects import check_fits
from planar_sim.protocol import TrialProtocol
from planar_sim.world import LOAD_FIELDS, STATE_FIELDS, BodyBatch, _native_layout, build_world
from tendon_model.design import GripperDesign

PAPER = GripperDesign.paper_optimum()


def _world():
    world = build_world(PAPER, check_fits(PAPER, "box:50x10"), TrialProtocol())
    h = world.hand
    return world, [h.pp1, h.dp1, h.pp2, h.dp2, h.belt, h.palm, world.body]


def _props(b: pymunk.Body) -> dict[str, float]:
    p, v = b.position, b.velocity
    return {"angle": b.angle, "x": p.x, "y": p.y, "vx": v.x, "vy": v.y, "w": b.angular_velocity}


@pytest.mark.parametrize("native", [True, False])
def test_reads_equal_the_properties_bit_for_bit(native):
    world, bodies = _world()
    for i, b in enumerate(bodies):  # distinct, awkward values on every body
        if b.body_type == pymunk.Body.DYNAMIC:
            b.angle = 0.1 + i / 7
            b.velocity = (1.0 / (i + 3), -2.0 / (i + 5))
            b.angular_velocity = -0.3 - i / 11
    world.space.step(1e-4)
    batch = BodyBatch(world.space, bodies, native=native)
    assert batch.native == (native and _native_layout() is not None)
    for b in bodies:
        ref = _props(b)
        for f in STATE_FIELDS:
            assert batch.state[batch.state_index(b, f)] == ref[f], f


@pytest.mark.parametrize("native", [True, False])
def test_writes_set_force_and_torque_of_the_asked_bodies_only(native):
    world, bodies = _world()
    batch = BodyBatch(world.space, bodies, native=native)
    pp1, dp2 = bodies[0], bodies[3]
    batch.load[batch.load_index(pp1, "torque")] = 1.0 / 3.0
    batch.load[batch.load_index(dp2, "fx")] = -2.0 / 7.0
    batch.load[batch.load_index(dp2, "fy")] = 5.5
    batch.write()
    assert pp1.torque == 1.0 / 3.0 and tuple(pp1.force) == (0.0, 0.0)
    assert tuple(dp2.force) == (-2.0 / 7.0, 5.5) and dp2.torque == 0.0
    for b in bodies[4:]:
        assert tuple(b.force) == (0.0, 0.0) and b.torque == 0.0
    assert set(LOAD_FIELDS) == {"fx", "fy", "torque"}


def test_a_body_of_another_space_is_refused():
    world, bodies = _world()
    batch = BodyBatch(world.space, bodies)
    with pytest.raises(ValueError, match="not in the batch"):
        batch.state_index(pymunk.Body(1.0, 1.0), "angle")


def test_trial_through_the_body_by_body_path_is_the_same(monkeypatch):
    """The fallback (an old Pymunk without batch iterators) gives the same trial bit for bit."""
    fast = trial_mod.run_trial(PAPER, "box:50x10", seed=1, trace=True)
    made = []

    def body_by_body(*args, **kw):
        batch = BodyBatch(*args, native=False, **kw)
        made.append(batch)
        return batch

    monkeypatch.setattr(world_mod, "BodyBatch", body_by_body)
    slow = trial_mod.run_trial(PAPER, "box:50x10", seed=1, trace=True)
    assert len(made) == 1 and not made[0].native  # the trial went through the fallback
    assert slow.fingerprint() == fast.fingerprint()
