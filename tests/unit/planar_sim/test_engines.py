"""One trial, two engines: the same disturbance draws, the same rules, the engine recorded."""

from __future__ import annotations

import math

import pytest

import planar_sim.trial as trial_mod
import planar_sim.trial_loop as loop_mod
from planar_sim.engine import MujocoSettings, PymunkSettings, engine_settings
from planar_sim.protocol import TrialProtocol
from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError, UnknownKeyError

PAPER = GripperDesign.paper_optimum()
_DRAWS = loop_mod._disturbance_draws


def test_engine_settings_resolve_names_and_refuse_unknown_ones():
    assert isinstance(engine_settings(None), PymunkSettings)
    assert isinstance(engine_settings(" MuJoCo "), MujocoSettings)
    s = MujocoSettings(substeps=2)
    assert engine_settings(s) is s
    assert engine_settings(s.to_dict()) == s
    with pytest.raises(UnknownKeyError, match="unknown engine 'ode'"):
        engine_settings("ode")
    with pytest.raises(UnknownKeyError, match="mujoco setting"):
        MujocoSettings().replace(timestep=1)
    with pytest.raises(ArgumentError, match="substeps"):
        MujocoSettings(substeps=0)
    with pytest.raises(ArgumentError, match="cone"):
        MujocoSettings(cone="round")


def test_reference_settings_are_finer():
    s = MujocoSettings()
    r = s.reference()
    assert r.substeps == 4 * s.substeps and r.iterations > s.iterations
    assert r.contact_timeconst == s.contact_timeconst  # the same contact model, solved finer


def _recorded_disturbances(monkeypatch, engine):
    """Run one trial and record the disturbance load at every lift step (N, N m, per metre of lift)."""
    seen = []

    def spy(seed, n):
        out = _DRAWS(seed, n)
        seen.append((seed, out))
        return out

    monkeypatch.setattr(loop_mod, "_disturbance_draws", spy)
    r = trial_mod.run_trial(PAPER, "box:150x30", TrialProtocol(lift_cap=0.1), seed=5, engine=engine)
    return r, seen


def test_the_same_seed_gives_the_same_disturbance_draws_in_both_engines(monkeypatch):
    pytest.importorskip("mujoco")
    rp, dp = _recorded_disturbances(monkeypatch, "pymunk")
    rm, dm = _recorded_disturbances(monkeypatch, "mujoco")
    assert rp.engine == "pymunk" and rm.engine == "mujoco"
    assert dp and dm and dp == dm  # same seed, the same sequence of directions and signs
    assert dp[0][0] == 5


def test_the_disturbance_the_engine_receives_follows_the_draws(monkeypatch):
    """The object load the engine gets at each lift step is the drawn direction times c_F*h."""
    pytest.importorskip("mujoco")
    from planar_sim import mujoco_world

    loads = []
    real_step = mujoco_world.MujocoEngine.step

    def step(self):
        i = self.load_index("object", "fx")
        loads.append((self.load[i], self.load[i + 1], self.state[self.state_index("palm", "y")]))
        real_step(self)

    monkeypatch.setattr(mujoco_world.MujocoEngine, "step", step)
    P = TrialProtocol(lift_cap=0.06)
    r = trial_mod.run_trial(PAPER, "box:150x30", P, seed=3, engine="mujoco")
    angles, _ = loop_mod._disturbance_draws(3, 10)
    pushed = [(fx, fy) for fx, fy, _ in loads if fx or fy]
    assert r.ended_by in ("cap", "fell", "ground") and pushed
    a = math.atan2(pushed[0][1], pushed[0][0]) % (2 * math.pi)
    assert a == pytest.approx(angles[0], abs=1e-9)  # the first draw, as in Pymunk
    n_per = int(round(P.disturbance_period / P.dt))
    if len(pushed) > n_per + 1:
        a2 = math.atan2(pushed[n_per + 1][1], pushed[n_per + 1][0]) % (2 * math.pi)
        assert a2 == pytest.approx(angles[1], abs=1e-9)


def test_mujoco_trial_is_deterministic():
    pytest.importorskip("mujoco")
    a = trial_mod.run_trial(PAPER, "box:50x30", seed=2, trace=True, engine="mujoco")
    b = trial_mod.run_trial(PAPER, "box:50x30", seed=2, trace=True, engine="mujoco")
    assert a.fingerprint() == b.fingerprint()


def test_branched_mujoco_lifts_equal_whole_trials():
    pytest.importorskip("mujoco")
    if not trial_mod.can_branch():
        pytest.skip("branching needs fork")
    seeds = [0, 4]
    branched = trial_mod.run_trials(PAPER, "cyl:80", seeds=seeds, engine="mujoco")
    whole = [trial_mod.run_trial(PAPER, "cyl:80", seed=s, engine="mujoco") for s in seeds]
    assert [r.fingerprint() | {"wall_time": 0} for r in branched] == [
        r.fingerprint() | {"wall_time": 0} for r in whole
    ]
