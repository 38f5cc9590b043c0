"""Tests of analysis.study: search space, samplers, budget, warm start, pruning, errors."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import optuna
import pytest

from analysis.study import (
    STUDY_PARAMS,
    AnalyticObjective,
    StudyError,
    budget_count,
    design_from_params,
    design_params,
    open_study,
    optimize,
    resolve_storage,
    suggest_design,
)
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.errors import ArgumentError, CrawlergripError, DesignError, UnknownKeyError

optuna.logging.set_verbosity(optuna.logging.WARNING)


def _trials(name: str, storage: str):
    return open_study(name, storage).get_trials(deepcopy=False)


@pytest.mark.parametrize("frac", [0.0, 1.0])
@pytest.mark.parametrize("R_I", [DESIGN_SPACE.lower[4], DESIGN_SPACE.upper[4]])
def test_extreme_corners_are_feasible(frac, R_I):
    lo, hi = DESIGN_SPACE.lower, DESIGN_SPACE.upper
    params = {
        "l_D": lo[0],
        "l_P": hi[1],
        "l_M": lo[2],
        "R_I": R_I,
        "r_I_frac": frac,
        "R_M": lo[5],
        "k_s": hi[6],
        "T_pt": lo[7],
    }
    d = suggest_design(optuna.trial.FixedTrial(params))
    assert d.r_I <= d.R_I - d.delta + 1e-12
    assert d.r_I >= DESIGN_SPACE.lower[3] - 1e-15
    assert d.in_design_space()


def test_random_suggestions_always_feasible():
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
    designs = []

    def obj(trial):
        designs.append(suggest_design(trial))
        return 0.0

    study.optimize(obj, n_trials=300)
    assert all(d.in_design_space() for d in designs)
    gap = np.array([d.R_I - d.delta - d.r_I for d in designs])
    assert gap.min() >= -1e-12
    # the dependent range is used fully: some designs come close to r_I = R_I - delta
    assert gap.min() < 2e-4


def test_params_round_trip_paper():
    p = GripperDesign.paper_optimum()
    params = design_params(p)
    assert tuple(params) == STUDY_PARAMS
    assert params["r_I_frac"] == pytest.approx(1.0)  # Table I: r_I = R_I - 1 mm
    back = design_from_params(params)
    np.testing.assert_allclose(back.to_vector(), p.to_vector(), rtol=0, atol=1e-12)


def test_design_outside_box_cannot_be_enqueued():
    d = GripperDesign.paper_optimum(l_D=0.090)
    with pytest.raises(DesignError, match="l_D"):
        design_params(d)


def _params(name, storage):
    return [t.params for t in _trials(name, storage)]


@pytest.mark.parametrize("sampler", ["tpe", "random", "cmaes"])
def test_same_seed_same_trials(tmp_path, sampler):
    pytest.importorskip("cmaes") if sampler == "cmaes" else None
    runs = []
    for seed in [3, 3, 4]:
        s = optimize(
            "s",
            ":memory:",
            n_trials=14,
            sampler=sampler,
            seed=seed,
            objective=AnalyticObjective(),
            prune_infeasible=False,
        )
        runs.append([t.params for t in s.study.get_trials(deepcopy=False)])
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]
    assert len(runs[0]) == 14


@pytest.mark.slow  # over 10 s
def test_budget_is_total_and_join_continues(tmp_path):
    st = f"sqlite:///{tmp_path}/b.db"
    s1 = optimize("b", st, n_trials=5, objective=AnalyticObjective(), prune_infeasible=False)
    assert s1.n_complete == 5
    s2 = optimize("b", st, n_trials=8, objective=AnalyticObjective(), prune_infeasible=False)
    assert s2.n_complete == 8
    s3 = optimize("b", st, n_trials=8, objective=AnalyticObjective(), prune_infeasible=False)
    assert s3.n_complete == 8  # budget already reached: nothing runs
    assert budget_count(_trials("b", st)) == 8


def test_user_attributes_recorded(tmp_path):
    st = f"sqlite:///{tmp_path}/u.db"
    optimize("u", st, n_trials=2, objective=AnalyticObjective(trials=2), prune_infeasible=False)
    t = _trials("u", st)[0]
    ua = t.user_attrs
    assert set(ua["design_mm"]) == {"l_D", "l_P", "l_M", "r_I", "R_I", "R_M", "k_s", "T_pt"}
    assert len(ua["objects"]) == 7 and len(ua["objects"][0]["heights"]) == 2
    assert {"score", "mean", "minimum", "valid", "versions", "wall_time_s", "worker"} <= set(ua)
    assert "optuna" in ua["versions"]
    assert t.value == pytest.approx(math.prod(1 + o["mean_lift_height"] for o in ua["objects"]))
    # design_mm is the design actually scored: r_I from its fraction of [4 mm, R_I - 1 mm]
    r_I = 4.0 + t.params["r_I_frac"] * (t.params["R_I"] * 1e3 - 1.0 - 4.0)
    assert ua["design_mm"]["r_I"] == pytest.approx(r_I, abs=1e-9)


@pytest.mark.slow  # over 10 s
def test_warm_start_enqueues_once(tmp_path):
    st = f"sqlite:///{tmp_path}/w.db"
    warm = [GripperDesign.from_vector(x) for x in DESIGN_SPACE.sample(3, seed=5, method="random")]
    kw = dict(objective=AnalyticObjective(), warm_start=warm, enqueue_paper=True, prune_infeasible=False)
    optimize("w", st, n_trials=6, **kw)
    trials = sorted(_trials("w", st), key=lambda t: t.number)
    expected = [GripperDesign.paper_optimum(), *warm]
    for t, d in zip(trials[:4], expected, strict=True):
        np.testing.assert_allclose(
            [t.user_attrs["design_mm"][k] for k in ("l_D", "r_I", "k_s")],
            [d.l_D * 1e3, d.r_I * 1e3, d.k_s * 1e-3],
            rtol=1e-9,
        )
    assert [t.user_attrs["origin"] for t in trials] == ["paper"] + ["warm_start"] * 3 + ["sampler"] * 2
    s = optimize("w", st, n_trials=7, **kw)
    assert s.n_complete == 7
    assert sum(t.user_attrs.get("origin") == "warm_start" for t in _trials("w", st)) == 3


def test_warm_start_from_screening_like_object(tmp_path):
    class Screened:
        def top(self, k):
            return [GripperDesign.paper_optimum(l_D=0.05)] * min(k, 1)

    st = f"sqlite:///{tmp_path}/ws.db"
    optimize(
        "ws", st, n_trials=2, objective=AnalyticObjective(), warm_start=Screened(), prune_infeasible=False
    )
    first = min(_trials("ws", st), key=lambda t: t.number)
    assert first.user_attrs["design_mm"]["l_D"] == pytest.approx(50.0)


@pytest.mark.slow  # over 10 s
def test_pruning_records_failed_rules_and_skips_evaluation(tmp_path):
    calls = []

    def rules(d):
        return ["grasp_force_min", "slider_end"] if d.l_D > 0.060 else []

    def objective(d):
        calls.append(d.l_D)
        return AnalyticObjective()(d)

    st = f"sqlite:///{tmp_path}/p.db"
    s = optimize("p", st, n_trials=12, sampler="random", objective=objective, rules=rules)
    trials = _trials("p", st)
    pruned = [t for t in trials if t.state == optuna.trial.TrialState.PRUNED]
    assert s.n_pruned == len(pruned) > 0 and s.n_complete + s.n_pruned == 12
    for t in pruned:
        assert t.params["l_D"] > 0.060
        assert t.user_attrs["failed_rules"] == ["grasp_force_min", "slider_end"]
        assert t.user_attrs["pruned_reason"] == "infeasible"
    assert all(v <= 0.060 for v in calls)  # pruned designs were never simulated


def test_invalid_simulation_is_pruned(tmp_path):
    @dataclass
    class Bad:
        score: float = math.nan
        valid: bool = False
        objects: tuple = ()

    st = f"sqlite:///{tmp_path}/i.db"
    s = optimize("i", st, n_trials=2, objective=lambda d: Bad(), prune_infeasible=False)
    assert s.n_pruned == 2
    assert {t.user_attrs["pruned_reason"] for t in _trials("i", st)} == {"invalid_simulation"}


def test_errors_are_recorded_and_repeated_errors_stop(tmp_path):
    def boom(d):
        raise RuntimeError("simulator exploded")

    st = f"sqlite:///{tmp_path}/e.db"
    with pytest.raises(StudyError, match="simulator exploded"):
        optimize("e", st, n_trials=10, objective=boom, prune_infeasible=False)
    trials = _trials("e", st)
    assert len(trials) == 3
    assert all("RuntimeError: simulator exploded" in t.user_attrs["error"] for t in trials)


def test_bad_input_raises_readable_errors(tmp_path):
    st = f"sqlite:///{tmp_path}/x.db"
    with pytest.raises(UnknownKeyError, match="unknown sampler 'bayes'; valid: tpe, cmaes, random"):
        optimize("x", st, n_trials=2, sampler="bayes", objective=AnalyticObjective())
    with pytest.raises(ArgumentError, match="n_trials=0 violates must be an integer >= 1"):
        optimize("x", st, n_trials=0, objective=AnalyticObjective())
    with pytest.raises(StudyError, match="not understood"):
        resolve_storage("mysqlish:/nowhere")
    with pytest.raises(StudyError, match="cannot open storage"):
        resolve_storage("nosuchdb://u:secret@localhost/x")
    with pytest.raises(StudyError, match="workers > 1"):
        optimize("x", ":memory:", n_trials=2, workers=2, objective=AnalyticObjective())
    with pytest.raises(UnknownKeyError, match="unknown study 'nope'"):
        optimize("x", st, n_trials=1, objective=AnalyticObjective(), prune_infeasible=False)
        open_study("nope", st)


def test_password_not_in_error():
    with pytest.raises(CrawlergripError) as e:
        resolve_storage("nosuchdb://user:hunter2@localhost/x")
    assert "hunter2" not in str(e.value)


def test_joined_study_must_have_same_scoring(tmp_path):
    st = f"sqlite:///{tmp_path}/j.db"
    optimize("j", st, n_trials=1, objective=AnalyticObjective(), trials_per_object=2, prune_infeasible=False)
    with pytest.raises(StudyError, match="trials_per_object"):
        optimize(
            "j", st, n_trials=2, objective=AnalyticObjective(), trials_per_object=3, prune_infeasible=False
        )


@pytest.mark.slow
def test_real_objective_tiny_budget(tmp_path):
    pytest.importorskip("planar_sim")
    from planar_sim import run_trial  # noqa: F401

    st = f"sqlite:///{tmp_path}/real.db"
    s = optimize(
        "real",
        st,
        n_trials=3,
        objects=["box:50x10", "cyl:20"],
        trials_per_object=1,
        enqueue_paper=True,
        seed=0,
    )
    assert s.n_complete + s.n_pruned + s.n_failed == 3 and s.n_failed == 0
    for t in _trials("real", st):
        if t.state == optuna.trial.TrialState.COMPLETE:
            objs = t.user_attrs["objects"]
            assert [o["object"] for o in objs] == ["box:50x10", "cyl:20"]
            assert all(len(o["heights"]) == 1 and o["outcomes"][0] != "invalid" for o in objs)
            assert t.value == pytest.approx(math.prod(1 + o["mean_lift_height"] for o in objs))


def _cheap(design):
    """A callable objective (not the analytic stand-in): its study records the simulation protocol."""
    return AnalyticObjective()(design)


def _config(name, storage):
    return open_study(name, storage).user_attrs["crawlergrip_config"]


def test_protocol_recorded_in_config_and_trials(tmp_path):
    from analysis.study import protocol_hash
    from planar_sim.protocol import TrialProtocol

    st = f"sqlite:///{tmp_path}/pr.db"
    optimize("pr", st, n_trials=2, objective=_cheap, prune_infeasible=False)
    cfg = _config("pr", st)
    assert cfg["protocol"] == TrialProtocol().to_dict()  # JSON round trip of every field is exact
    h = protocol_hash(TrialProtocol().to_dict())
    assert len(h) == 12 and h != protocol_hash(TrialProtocol(dt=1e-3).to_dict())
    for t in _trials("pr", st):
        assert t.user_attrs["protocol"] == {"dt": TrialProtocol().dt, "hash": h}
        assert "versions" in t.user_attrs


def test_join_with_another_protocol_is_refused_naming_the_fields(tmp_path):
    from planar_sim.protocol import TrialProtocol

    st = f"sqlite:///{tmp_path}/pj.db"
    optimize("pj", st, n_trials=1, objective=_cheap, prune_infeasible=False)
    d = TrialProtocol()
    want = rf"another simulation protocol: dt {d.dt:g} -> 0\.001, iterations {d.iterations} -> 30"
    with pytest.raises(StudyError, match=want) as e:
        optimize(
            "pj",
            st,
            n_trials=2,
            objective=_cheap,
            prune_infeasible=False,
            protocol=TrialProtocol(dt=1e-3, iterations=30),
        )
    assert "\n" not in str(e.value) and "joint_correction" not in str(e.value)
    s = optimize("pj", st, n_trials=2, objective=_cheap, prune_infeasible=False, protocol=TrialProtocol())
    assert s.n_complete == 2  # the same protocol, given explicitly, joins


def test_study_without_recorded_protocol_is_joined(tmp_path):
    """Backward compatibility: studies created before the protocol was recorded stay usable."""
    from planar_sim.protocol import TrialProtocol

    st = f"sqlite:///{tmp_path}/old.db"
    optimize("old", st, n_trials=1, objective=_cheap, prune_infeasible=False)
    study = open_study("old", st)
    cfg = dict(study.user_attrs["crawlergrip_config"])
    del cfg["protocol"]
    study.set_user_attr("crawlergrip_config", cfg)
    s = optimize(
        "old", st, n_trials=2, objective=_cheap, prune_infeasible=False, protocol=TrialProtocol(dt=1e-3)
    )
    assert s.n_complete == 2
    assert s.record(importance="none", n_boot=0).n_complete == 2  # and it can be summarized


def test_analytic_stand_in_records_no_protocol(tmp_path):
    st = f"sqlite:///{tmp_path}/an.db"
    optimize("an", st, n_trials=1, objective=AnalyticObjective(), prune_infeasible=False)
    assert _config("an", st)["protocol"] is None
    assert "protocol" not in _trials("an", st)[0].user_attrs


@pytest.mark.parametrize("name", ["../evil", "a/b", "a\\b", "my study", "..", "x;rm", ""])
def test_unsafe_names_are_refused_for_the_default_storage(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises((StudyError, ArgumentError)):
        optimize(name, None, n_trials=1, objective=AnalyticObjective(), prune_infeasible=False)
    if name:
        with pytest.raises(StudyError, match="letters, digits and _ . -"):
            resolve_storage(None, name)
    assert list(tmp_path.iterdir()) == []  # no database file was created anywhere here


def test_safe_name_default_storage_and_explicit_storage_any_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    optimize("ok-1.v2_x", None, n_trials=1, objective=AnalyticObjective(), prune_infeasible=False)
    assert (tmp_path / "ok-1.v2_x.db").exists()
    # with an explicit storage the name is only a key in the database: any text works
    s = optimize(
        "my study/1",
        f"sqlite:///{tmp_path}/e.db",
        n_trials=1,
        objective=AnalyticObjective(),
        prune_infeasible=False,
    )
    assert s.n_complete == 1


def test_cli_study_show_refuses_unsafe_name_in_one_line(capsys):
    from analysis.cli import main

    assert main(["study", "show", "--study", "../x"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no path separators" in err
