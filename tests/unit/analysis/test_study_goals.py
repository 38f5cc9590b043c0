"""Two goals at once and a staged, pruned objective (issue 25)."""

from __future__ import annotations

import json
import subprocess
import sys

import optuna
import pytest
from analysis_fakes import toy_trial

from analysis.scoring import score_design, score_design_staged
from analysis.study import (
    AnalyticObjective,
    SimulationObjective,
    StudyError,
    StudyRecord,
    default_space,
    make_pruner,
    optimize,
    parse_objectives,
    pruner_config,
    stage_order,
)
from analysis.study._objective import TrialObjective
from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError, UnknownKeyError
from tendon_model.statics import precision_band

optuna.logging.set_verbosity(optuna.logging.WARNING)

OBJECTS = ("box:50x10", "cyl:20", "cyl:8", "box:150x30")


def test_staged_score_equals_the_plain_score():
    """Stage 1 then stage 2 gives score_design's numbers (same seeds per object and trial)."""
    d = GripperDesign.paper_optimum(T_pt=30.0)
    steps = []
    staged = score_design_staged(
        d,
        OBJECTS,
        trials=3,
        seed=7,
        trial_fn=toy_trial,
        order=[2, 1, 0, 3],
        on_step=lambda *a: steps.append(a),
    )
    plain = score_design(d, OBJECTS, trials=3, seed=7, trial_fn=toy_trial)
    assert staged.to_dict()["objects"] == plain.to_dict()["objects"]
    assert staged.score == plain.score
    # the partial eq. 11 after each object of stage 1: prod (1 + h_i0) over those done, in order
    assert [k for k, _, _ in steps] == [1, 2, 3, 4]
    assert [r["object"] for r in steps[-1][2]] == ["cyl:8", "cyl:20", "box:50x10", "box:150x30"]
    h0 = {o.object: o.lift_heights[0] for o in plain.objects}
    expect = 1.0
    for (_, value, _), name in zip(steps, ["cyl:8", "cyl:20", "box:50x10", "box:150x30"], strict=True):
        expect *= 1.0 + h0[name]
        assert value == pytest.approx(expect, rel=1e-15)


def test_staged_score_of_a_real_simulation_equals_score_design():
    d = GripperDesign.paper_optimum()
    objs = ["cyl:20", "box:50x10"]
    a = score_design(d, objs, trials=2, seed=3)
    b = score_design_staged(d, objs, trials=2, seed=3, order=[1, 0])
    assert a.to_dict()["objects"] == b.to_dict()["objects"]


def test_stage_order_is_cheapest_first():
    from planar_sim.objects import PAPER_OBJECTS

    assert [PAPER_OBJECTS[i] for i in stage_order(None)][:2] == ["cyl:8", "cyl:20"]
    assert stage_order(["box:50x30", "cyl:8", "box:7x7"]) == [1, 0, 2]


def _staged_objective(n_trials, trial_fn=toy_trial, pruner="sha"):
    cfg = pruner_config({"name": pruner, "min_resource": 1, "reduction_factor": 2}, len(OBJECTS))
    return (
        TrialObjective(
            evaluate=SimulationObjective(OBJECTS, 2, 0, None, None, trial_fn),
            rules=None,
            n_trials=n_trials,
            constants={},
            search=default_space(),
            base=GripperDesign.paper_optimum(),
            pruner=cfg,
            order=tuple(stage_order(OBJECTS)),
        ),
        cfg,
    )


def test_pruned_objective_reports_intermediate_values_and_keeps_the_reason():
    obj, cfg = _staged_objective(30)
    study = optuna.create_study(
        direction="maximize", sampler=optuna.samplers.RandomSampler(seed=0), pruner=make_pruner(cfg)
    )
    study.optimize(obj, n_trials=30, catch=(Exception,))
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    pruned = [t for t in study.trials if t.user_attrs.get("pruned_reason") == "pruner"]
    assert done and pruned
    for t in done:  # every object's first trial reported, in cost order
        assert sorted(t.intermediate_values) == [1, 2, 3, 4]
        # the final value is the full eq. 11, not the last partial product
        assert t.value == pytest.approx(
            score_design(
                StudyRecord.from_study(study, importance="none", n_boot=1).design_of(t.number),
                OBJECTS,
                trials=2,
                seed=0,
                trial_fn=toy_trial,
            ).score,
            rel=1e-12,
        )
    for t in pruned:
        k = t.user_attrs["pruned_at_step"]
        assert t.state == optuna.trial.TrialState.PRUNED
        assert t.user_attrs["pruner"] == "sha" and max(t.intermediate_values) == k <= 4
        assert t.user_attrs["pruned_value"] == t.intermediate_values[k]
        assert len(t.user_attrs["stage1"]) == k and "score" not in t.user_attrs  # stage 2 never ran
    # designs toy_trial makes invalid on cyl:8 (T_pt > 40 N) stop at step 1, as invalid simulations
    inv = [t for t in study.trials if t.user_attrs.get("pruned_reason") == "invalid_simulation"]
    assert inv and all(t.user_attrs["pruned_at_step"] == 1 for t in inv)


def test_pruner_is_recorded_and_a_resume_with_another_is_refused(tmp_path):
    storage = f"journal:{tmp_path}/p.log"
    kw = dict(objects=["cyl:8"], trials_per_object=1, jit=False)
    with pytest.raises(ArgumentError, match="pruner"):  # the analytic stand-in cannot be staged
        optimize("p", storage, n_trials=1, objective=AnalyticObjective(), pruner="sha")
    with pytest.raises(UnknownKeyError, match="pruner"):
        optimize("p", storage, n_trials=1, pruner="median", **kw)
    cfg = pruner_config("hyperband", 7)
    assert cfg == {"name": "hyperband", "min_resource": 1, "reduction_factor": 3, "n_steps": 7}
    assert isinstance(make_pruner(cfg), optuna.pruners.HyperbandPruner)
    with pytest.raises(ArgumentError, match=r"min_resource=9 violates .*\[1, 7\]"):
        pruner_config({"name": "sha", "min_resource": 9}, 7)
    assert pruner_config("sha:3:2", 7) == {
        "name": "sha",
        "min_resource": 3,
        "reduction_factor": 2,
        "n_steps": 7,
    }
    with pytest.raises(ArgumentError, match="NAME:MIN_RESOURCE"):
        pruner_config("sha:x", 7)


@pytest.mark.slow
def test_a_pruned_simulation_study_records_its_pruner(tmp_path):
    storage = f"journal:{tmp_path}/s.log"
    kw = dict(objects=["cyl:8", "cyl:20"], trials_per_object=2, jit=False, seed=0)
    s = optimize("s", storage, n_trials=3, pruner="sha", **kw)
    cfg = s.study.user_attrs["crawlergrip_config"]
    assert cfg["pruner"]["name"] == "sha" and cfg["pruner"]["n_steps"] == 2
    assert all(t.intermediate_values for t in s.study.trials if t.state.name == "COMPLETE")
    optimize("s", storage, n_trials=4, **kw)  # the study's own pruner is kept
    with pytest.raises(StudyError, match="pruner sha"):
        optimize("s", storage, n_trials=5, pruner="none", **kw)


def test_two_goal_study_lists_its_pareto_front(tmp_path):
    storage = f"journal:{tmp_path}/mo.log"
    s = optimize(
        "mo",
        storage,
        n_trials=24,
        objective=AnalyticObjective(),
        objectives="score,precision_band",
        prune_infeasible=False,
        seed=2,
    )
    assert s.study.directions == [optuna.study.StudyDirection.MAXIMIZE] * 2
    rec = StudyRecord.from_study(s.study, importance="none", n_boot=10)
    front = {t.number for t in s.study.best_trials}
    assert front and set(rec.pareto) == front
    d = rec.to_dict()
    assert d["objectives"] == ["score", "precision_band"]
    for p in d["pareto_front"]:
        # each goal of a front trial is the trial's own: the band recomputed from its design
        design = rec.design_of(p["trial"])
        assert p["values"]["precision_band"] == pytest.approx(
            float(precision_band(design, 0.020).band), rel=1e-12
        )
    # no front trial is dominated by any complete trial
    pts = [(r["goal_score"], r["goal_precision_band"]) for r in rec.rows if r["state"] == "COMPLETE"]
    for p in d["pareto_front"]:
        a, b = p["values"]["score"], p["values"]["precision_band"]
        assert not any(x >= a and y >= b and (x > a or y > b) for x, y in pts)
    # the CLI: study show --json lists the front and --plot draws it; report resolves trial:N
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "analysis",
            "study",
            "show",
            "--study",
            "mo",
            "--storage",
            storage,
            "--json",
            "--no-rescore",
            "--importance",
            "none",
            "--n-boot",
            "10",
            "--plot",
            str(tmp_path / "plots"),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert {p["trial"] for p in out["pareto_front"]} == front
    assert (tmp_path / "plots" / "pareto.png").stat().st_size > 1000
    with pytest.raises(StudyError, match="objectives score,precision_band; this run asks score"):
        optimize("mo", storage, n_trials=25, objective=AnalyticObjective(), objectives="score")


def test_report_design_trial_n_resolves_the_trial(tmp_path):
    storage = f"journal:{tmp_path}/rt.log"
    optimize("rt", storage, n_trials=3, objective=AnalyticObjective(), prune_infeasible=False)
    base = [
        sys.executable,
        "-m",
        "analysis",
        "report",
        "--study",
        "rt",
        "--storage",
        storage,
        "--out",
        str(tmp_path / "r"),
    ]
    r = subprocess.run([*base, "--design", "trial:99"], capture_output=True, text=True)
    assert r.returncode == 2 and "trial=99" in r.stderr and "0..2" in r.stderr
    r = subprocess.run([*base, "--design", "trial:x"], capture_output=True, text=True)
    assert r.returncode == 2 and "trial:N" in r.stderr


@pytest.mark.parametrize(
    "spec, expect",
    [("score", ("score",)), ("score, precision_band@50", ("score", "precision_band@50")), (None, ("score",))],
)
def test_parse_objectives(spec, expect):
    assert parse_objectives(spec) == expect


@pytest.mark.parametrize(
    "spec, words",
    [("score,score", "once"), ("scor", "unknown objective"), ("precision_band@0", "[1, 300] mm")],
)
def test_bad_objectives_name_the_goal(spec, words):
    with pytest.raises((ArgumentError, UnknownKeyError), match=words.replace("[", r"\[").replace("]", r"\]")):
        parse_objectives(spec)


def test_multi_objective_refuses_cmaes_and_a_pruner():
    with pytest.raises(ArgumentError, match="sampler"):
        optimize(
            "x",
            ":memory:",
            n_trials=1,
            objective=AnalyticObjective(),
            objectives="score,mean",
            sampler="cmaes",
        )
    with pytest.raises(ArgumentError, match="single goal"):
        optimize("x", ":memory:", n_trials=1, objectives="score,mean", pruner="sha")


def test_compiled_loop_in_a_worker_is_on_while_it_runs_and_restored(monkeypatch):
    from analysis.study._workers import _compiled_loop
    from planar_sim import jit

    if jit.available() or jit._import_failure():
        pytest.skip(f"compiled loop unavailable: {jit.available() or jit._import_failure()}")
    import os

    # the default mode (CRAWLERGRIP_JIT unset), whatever an earlier test in this process set
    monkeypatch.setitem(jit._state, "mode", "auto")
    monkeypatch.setitem(jit._state, "on", False)
    monkeypatch.setitem(jit._state, "bad", None)
    before, env = jit.enabled(), os.environ.get("CRAWLERGRIP_JIT")
    with _compiled_loop(True):
        assert jit.enabled()
    assert jit.enabled() == before and os.environ.get("CRAWLERGRIP_JIT") == env
    with _compiled_loop(False):
        assert jit.enabled() == before


def test_trials_record_whether_they_ran_compiled():
    obj, cfg = _staged_objective(3)
    study = optuna.create_study(direction="maximize", sampler=optuna.samplers.RandomSampler(seed=1))
    study.optimize(obj, n_trials=3, catch=(Exception,))
    from planar_sim import jit

    scored = [t for t in study.trials if "score" in t.user_attrs]
    assert scored and all(t.user_attrs["jit"] is jit.enabled() for t in scored)
