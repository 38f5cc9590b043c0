"""Branched lifts (planar_sim.run_trials) against whole trials (planar_sim.run_trial), bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import planar_sim.trial as trial_mod
import planar_sim.trial_loop as loop_mod
from analysis.scoring import score_design
from planar_sim import SimulationError, TrialProtocol, can_branch, run_trial, run_trials
from tendon_model.design import GripperDesign

pytestmark = pytest.mark.skipif(not can_branch(), reason="branching forks, on Linux only")

PAPER = GripperDesign.paper_optimum()


def _same(a, b) -> None:
    da, db = a.to_dict(), b.to_dict()
    da.pop("wall_time")
    db.pop("wall_time")
    assert da == db
    assert (a.traces is None) == (b.traces is None)
    if a.traces is not None:
        assert a.traces.keys() == b.traces.keys()
        for k in a.traces:
            assert np.array_equal(a.traces[k], b.traces[k]), k


@pytest.fixture
def fork_count(monkeypatch):
    """Counts the forks at the lift start in this (the parent) process."""
    calls = []
    real = loop_mod.branch_lifts

    def counting(seeds, child):
        calls.append(list(seeds))
        return real(seeds, child)

    monkeypatch.setattr(loop_mod, "branch_lifts", counting)
    return calls


@pytest.mark.parametrize("obj", ["box:50x10", "cyl:80"])
def test_branched_lifts_equal_whole_trials(obj, fork_count):
    seeds = [0, 5, 2]
    whole = [run_trial(PAPER, obj, seed=s, trace=True) for s in seeds]
    branched = run_trials(PAPER, obj, seeds=seeds, trace=True)
    assert fork_count == [seeds]  # the lifts were branched, once
    assert [r.seed for r in branched] == seeds
    # the seeds matter: the lifts differ, so equality below is not trivially true
    assert len({r.lift_height for r in whole}) > 1
    for a, b in zip(whole, branched, strict=True):
        _same(a, b)


def test_trial_that_ends_before_the_lift_is_shared(fork_count):
    """Without a lift the seed draws nothing: no fork, one result per seed, each a whole trial's."""
    seeds = [3, 1]
    no_lift = TrialProtocol(lift=False)
    branched = run_trials(PAPER, "box:150x30", no_lift, seeds=seeds)
    assert fork_count == []
    assert [b.ended_by for b in branched] == ["no_lift", "no_lift"]
    assert [b.seed for b in branched] == seeds
    for s, b in zip(seeds, branched, strict=True):
        _same(run_trial(PAPER, "box:150x30", no_lift, seed=s), b)


def test_without_fork_the_trials_run_whole(monkeypatch, fork_count):
    monkeypatch.setattr(trial_mod, "can_branch", lambda: False)
    a = run_trials(PAPER, "box:150x30", seeds=[0, 1])
    assert fork_count == []
    for s, r in zip([0, 1], a, strict=True):
        _same(run_trial(PAPER, "box:150x30", seed=s), r)


def test_a_failing_branch_raises_in_the_parent(monkeypatch):
    real = loop_mod._disturbance_draws

    def draws(seed, n):
        if seed == 7:
            raise ValueError("draws of seed 7 failed")
        return real(seed, n)

    monkeypatch.setattr(loop_mod, "_disturbance_draws", draws)
    with pytest.raises(ValueError, match="seed 7"):
        run_trials(PAPER, "box:150x30", seeds=[0, 7, 1])


def test_seeds_are_checked():
    with pytest.raises(ValueError, match="seeds"):
        run_trials(PAPER, "box:150x30", seeds=[])
    with pytest.raises(ValueError, match="seed"):
        run_trials(PAPER, "box:150x30", seeds=[0, -1])


def test_score_design_branches_and_equals_whole_trials(fork_count):
    objs = ["box:50x10", "cyl:80"]
    branched = score_design(PAPER, objs, trials=3, seed=4)
    assert len(fork_count) == 2  # one closing per object
    whole = score_design(PAPER, objs, trials=3, seed=4, trial_fn=run_trial)  # one task per trial
    assert len(fork_count) == 2
    for a, b in zip(branched.objects, whole.objects, strict=True):
        assert a.lift_heights == b.lift_heights
        assert a.outcomes == b.outcomes
        assert a.seeds == b.seeds


def test_lost_child_is_reported(monkeypatch):
    """A child that dies without a result (here: exits at once) is a SimulationError naming its seed."""
    import os

    real = loop_mod._disturbance_draws

    def draws(seed, n):
        if seed == 9:
            os._exit(3)
        return real(seed, n)

    monkeypatch.setattr(loop_mod, "_disturbance_draws", draws)
    with pytest.raises(SimulationError, match="seed 9"):
        run_trials(PAPER, "box:150x30", seeds=[1, 9, 2])
