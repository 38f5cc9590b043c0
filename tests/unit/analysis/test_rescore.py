"""Re-scoring a study's best designs at reference settings, and the robust objective of studies.

Every study here is tiny (a few trials, one or two objects) and scored by fakes
(``analysis_fakes.dt_trial``: the lift height depends on the time step, so the
ranking by the study's score and by the reference score differ).
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import optuna
import pytest
from analysis_fakes import FakeTrial, dt_objective, dt_trial

import analysis.scoring
import analysis.study._objective
from analysis.cli import main
from analysis.scoring import ROBUST_RANDOMIZATION
from analysis.study import AnalyticObjective, StudyError, StudyRecord, open_study, optimize, rescore
from planar_sim.protocol import TrialProtocol
from tendon_model.errors import ArgumentError

optuna.logging.set_verbosity(optuna.logging.WARNING)

OBJS = ["box:50x10", "cyl:20"]
OUTCOMES = {"power", "pinch", "dropped", "ejected", "invalid"}


def _study(tmp_path, name="r", n=5):
    """A study of ``dt_objective`` (scores at dt = 1 ms: longer DPs score higher)."""
    st = f"sqlite:///{tmp_path}/{name}.db"
    optimize(
        name,
        st,
        n_trials=n,
        sampler="random",
        seed=1,
        objects=OBJS,
        objective=dt_objective,
        prune_infeasible=False,
    )
    return st


class CountingTrial:
    """``dt_trial`` that counts its calls (in this process) and records the protocols it gets."""

    def __init__(self):
        self.calls = 0
        self.protocols = []
        self.objects = []

    def __call__(self, design, obj, protocol=None, seed=0):
        self.calls += 1
        self.protocols.append(protocol)
        self.objects.append(obj)
        return dt_trial(design, obj, protocol=protocol, seed=seed)


def _tiny_rescore(monkeypatch, top=3, trials=2, trial_fn=dt_trial):
    """Shrink the re-scoring and make the default trial function a fake (in-process runs)."""
    monkeypatch.setattr(rescore, "RESCORE_TOP", top)
    monkeypatch.setattr(rescore, "RESCORE_TRIALS", trials)
    monkeypatch.setattr(analysis.scoring, "_default_trial_fn", lambda: trial_fn)


@pytest.mark.slow  # over 10 s
def test_best_params_is_the_best_at_reference_not_the_best_at_default(tmp_path):
    st = _study(tmp_path)
    study = open_study("r", st)
    res = rescore.rescore_study(study, top=5, trials=2, workers=1, trial_fn=dt_trial)
    assert [d.rank for d in res.designs] == [1, 2, 3, 4, 5]
    assert res.settings.protocol["dt"] == pytest.approx(TrialProtocol().reference().dt)
    assert res.settings.protocol["iterations"] == 5 * TrialProtocol().iterations
    assert res.settings.objects == OBJS and res.settings.trials == 2
    l_D = [d.design_mm["l_D"] for d in res.designs]
    assert l_D == sorted(l_D, reverse=True)  # the study ranks long DPs first ...
    assert res.best.rank == 5  # ... the reference settings the shortest of them
    for d in res.designs:  # eq. 11 over the two objects, each at 10 (0.08 m - l_D)
        h = 10.0 * (0.08 - d.design_mm["l_D"] * 1e-3)
        assert d.reference_score == pytest.approx((1 + h) ** 2)
        assert d.ratio == pytest.approx(d.reference_score / d.value)
    rec = StudyRecord.from_study(study, importance="none", n_boot=0)
    d = rescore.merge_rescore(rec.to_dict(), res)
    assert d["best_params_source"] == "reference"
    assert d["best_params"] == res.best.design_mm and d["best_trial"] == res.best.number
    assert d["best_value"] == pytest.approx(res.best.reference_score)
    assert d["best_params_default_settings"] == pytest.approx(rec.best_params_mm())
    assert d["best_trial_default_settings"] == rec.best["number"] == res.designs[0].number
    assert d["best_params"] != d["best_params_default_settings"]
    # without randomization the robust statistic is the worst object's reference mean lift
    assert d["rescore"]["robust_statistic"]["name"] == "minimum"
    assert d["robust_best_params"] == res.robust_best.design_mm
    json.dumps(d)  # JSON-able


def test_cache_is_used_on_the_second_call(tmp_path):
    st = _study(tmp_path)
    fn = CountingTrial()
    first = rescore.rescore_study(open_study("r", st), top=3, trials=2, workers=1, trial_fn=fn)
    assert fn.calls == 3 * len(OBJS) * 2 and first.n_cached == 0
    assert all(p.dt == pytest.approx(TrialProtocol().reference().dt) for p in fn.protocols)
    again = rescore.rescore_study(open_study("r", st), top=3, trials=2, workers=1, trial_fn=fn)
    assert fn.calls == 12 and again.n_cached == 3 and again.wall_time_s == 0.0
    assert [x.reference for x in again.designs] == [x.reference for x in first.designs]
    keys = [k for k in open_study("r", st).user_attrs if k.startswith("crawlergrip_rescore:")]
    assert keys == ["crawlergrip_rescore:" + first.settings.digest()]
    # one more design in the top list: only that one is scored
    rescore.rescore_study(open_study("r", st), top=4, trials=2, workers=1, trial_fn=fn)
    assert fn.calls == 12 + len(OBJS) * 2
    # other settings (seed, trials) have another digest: scored again
    rescore.rescore_study(open_study("r", st), top=1, trials=2, seed=7, workers=1, trial_fn=fn)
    assert fn.calls == 16 + len(OBJS) * 2
    rescore.rescore_study(open_study("r", st), top=1, trials=2, workers=1, trial_fn=fn, use_cache=False)
    assert fn.calls == 20 + len(OBJS) * 2


def test_pool_gives_the_in_process_numbers(tmp_path):
    st = _study(tmp_path, n=3)
    study = open_study("r", st)
    one = rescore.rescore_study(study, top=2, trials=2, workers=1, trial_fn=dt_trial, use_cache=False)
    two = rescore.rescore_study(study, top=2, trials=2, workers=2, trial_fn=dt_trial, use_cache=False)

    def strip(r):
        return [{k: v for k, v in d.reference.items() if k != "wall_time_s"} for d in r.designs]

    assert strip(one) == strip(two)


def test_cli_show_json_keys_table_and_cache(tmp_path, monkeypatch, capsys):
    st = _study(tmp_path)
    fn = CountingTrial()
    _tiny_rescore(monkeypatch, top=3, trials=2, trial_fn=fn)
    argv = ["study", "show", "--study", "r", "--storage", st, "--importance", "none", "--n-boot", "0"]
    assert main([*argv, "--json", "--workers", "1"]) == 0
    out = capsys.readouterr()
    assert out.err == ""  # no progress bar when stderr is not a terminal
    d = json.loads(out.out)
    assert fn.calls == 3 * len(OBJS) * 2
    for k in (
        "best_params",
        "best_trial",
        "best_value",
        "best_params_source",
        "best_params_default_settings",
        "best_value_default_settings",
        "best_trial_default_settings",
        "robust_best_params",
        "robust_best_trial",
        "rescore",
    ):
        assert k in d, k
    r = d["rescore"]
    assert r["status"] == "done" and len(r["table"]) == 3 and r["settings"]["trials_per_object"] == 2
    assert [row["rank"] for row in r["table"]] == [1, 2, 3]
    assert {"trial", "default_score", "reference_score", "ratio", "reference_minimum_m"} <= set(r["table"][0])
    for key in ("best_outcomes", "robust_best_outcomes"):
        assert list(r[key]) == OBJS
        for counts in r[key].values():
            assert set(counts) == OUTCOMES and sum(counts.values()) == 2
    assert r["best_outcomes"]["box:50x10"]["pinch"] == 2 and r["best_outcomes"]["cyl:20"]["power"] == 2
    assert set(d["best_params"]) == {"l_D", "l_P", "l_M", "r_I", "R_I", "R_M", "k_s", "T_pt"}
    # the second show reads the cache: no trial runs
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert fn.calls == 12
    assert "3 from the cache" in text and "rank   trial" in text
    assert "best at reference settings: trial" in text and "robust best (" in text
    assert "best at the study's settings: trial" in text
    # --no-rescore: the study's own best, marked as such
    assert main([*argv, "--json", "--no-rescore"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["rescore"]["status"] == "skipped" and "--no-rescore" in d["rescore"]["note"]
    assert d["best_params_source"] == "default_settings"
    assert d["best_params"] == d["best_params_default_settings"] and d["robust_best_params"] is None


def test_analytic_study_is_not_rescored(tmp_path):
    st = f"sqlite:///{tmp_path}/a.db"
    optimize("a", st, n_trials=3, objective=AnalyticObjective(), prune_infeasible=False)
    study = open_study("a", st)
    res = rescore.rescore_study(study, workers=1)
    assert res.designs == [] and "analytic" in res.note
    d = rescore.merge_rescore(StudyRecord.from_study(study, importance="none", n_boot=0).to_dict(), res)
    assert d["best_params"] == d["best_params_default_settings"] and d["rescore"]["status"] == "skipped"


def test_bad_rescore_input_names_the_field(tmp_path):
    study = open_study("r", _study(tmp_path, n=2))
    with pytest.raises(ArgumentError, match="workers"):
        rescore.rescore_study(study, workers=0)
    with pytest.raises(ArgumentError, match="top"):
        rescore.rescore_study(study, top=0)
    with pytest.raises(ArgumentError, match="trials"):
        rescore.rescore_study(study, trials=0)


@pytest.mark.slow  # over 10 s
def test_summary_has_the_table_both_designs_and_no_machine_path(tmp_path, monkeypatch):
    spec = importlib.util.spec_from_file_location(
        "summarize", Path(__file__).parents[3] / "studies" / "summarize.py"
    )
    summarize = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(summarize)
    st = _study(tmp_path, name="sm", n=4)
    _tiny_rescore(monkeypatch, top=3, trials=2)
    monkeypatch.chdir(tmp_path)
    jp, mp = summarize.summarize("sm", st, tmp_path / "out", tmp_path / "plots", workers=1)
    d = json.loads(jp.read_text())
    md = mp.read_text()
    assert d["storage"] == "sqlite:///sm.db"
    assert d["plots"] and all(not p.startswith("/") for p in d["plots"])
    assert str(tmp_path) not in jp.read_text() and str(tmp_path) not in md
    assert d["best_params_source"] == "reference" and d["rescore"]["best_outcomes"]
    assert "## Re-scoring at reference settings" in md
    head = "| rank | trial | score (study) | score (study settings, re-scoring seeds) | score (reference) "
    assert head in md
    # the same-seed column is filled: the study-settings score of every re-scored design
    assert all(row["study_settings_score"] is not None for row in d["rescore"]["table"])
    assert "robust best (reference)" in md and "best (study settings)" in md
    assert "Per-object outcomes at reference settings" in md and "pinch 2" in md


@pytest.mark.slow
def test_robust_flag_is_recorded_used_and_a_different_resume_is_refused(tmp_path, monkeypatch, capsys):
    fn = CountingTrial()
    monkeypatch.setattr(analysis.scoring, "_default_trial_fn", lambda: fn)
    st = f"sqlite:///{tmp_path}/rb.db"
    kw = {"objects": ["box:50x10"], "trials_per_object": 2, "prune_infeasible": False}
    optimize("rb", st, n_trials=2, randomize=True, **kw)
    cfg = open_study("rb", st).user_attrs["crawlergrip_config"]
    assert cfg["randomization"] == json.loads(json.dumps(ROBUST_RANDOMIZATION.to_dict()))
    # the trials got randomized protocols and objects, drawn per trial
    assert fn.calls == 4
    belts = [p.friction_belt for p in fn.protocols]
    # per trial seed (common random numbers: both designs see the same two draws)
    assert len(set(belts)) == 2 and belts[:2] == belts[2:] and all(0.7 <= b <= 1.3 for b in belts)
    assert all(400.0 <= o.density <= 600.0 for o in fn.objects)
    assert all(-0.005 <= p.placement_offset <= 0.005 for p in fn.protocols)
    with pytest.raises(StudyError, match="randomization robust; this run asks none") as e:
        optimize("rb", st, n_trials=3, **kw)
    assert "\n" not in str(e.value) and "--robust" in str(e.value)
    assert optimize("rb", st, n_trials=3, randomize=True, **kw).n_complete == 3
    # from the command line: one line, exit status 2; with --robust it joins
    argv = ["optimize", "--study", "rb", "--storage", st, "--trials", "4", "--objects", "box:50x10"]
    argv += ["--trials-per-object", "2", "--no-prune"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("crawlergrip: error:") and "randomization" in err
    assert main([*argv, "--robust"]) == 0
    assert "robust" in capsys.readouterr().out
    # a plain study refuses a robust run
    optimize("plain", st, n_trials=1, **kw)
    assert open_study("plain", st).user_attrs["crawlergrip_config"]["randomization"] is None
    with pytest.raises(StudyError, match="randomization none; this run asks robust"):
        optimize("plain", st, n_trials=2, randomize=True, **kw)
    with pytest.raises(ArgumentError, match="randomize"):
        optimize("an", st, n_trials=1, objective=AnalyticObjective(), randomize=True, prune_infeasible=False)


def test_rescoring_a_robust_study_keeps_its_randomization(tmp_path, monkeypatch):
    monkeypatch.setattr(analysis.scoring, "_default_trial_fn", lambda: dt_trial)
    st = f"sqlite:///{tmp_path}/rr.db"
    optimize("rr", st, n_trials=2, objects=OBJS, trials_per_object=1, randomize=True, prune_infeasible=False)
    fn = CountingTrial()
    res = rescore.rescore_study(open_study("rr", st), top=2, trials=2, workers=1, trial_fn=fn)
    assert res.settings.randomization == json.loads(json.dumps(ROBUST_RANDOMIZATION.to_dict()))
    assert all(p.dt == pytest.approx(TrialProtocol().reference().dt) for p in fn.protocols)
    grounds = [p.friction_ground for p in fn.protocols]  # drawn per trial seed, the same for each design
    assert len(set(grounds)) == len(OBJS) * 2 and grounds[:4] == grounds[4:]
    assert res.robust_statistic == "score" and res.robust_best is res.best


def test_default_switch_is_one_constant(tmp_path, monkeypatch):
    monkeypatch.setattr(analysis.study._objective, "ROBUST_BY_DEFAULT", True)
    monkeypatch.setattr(
        analysis.scoring, "_default_trial_fn", lambda: lambda d, o, protocol, seed: FakeTrial(0.1, "pinch")
    )
    st = f"sqlite:///{tmp_path}/df.db"
    optimize("df", st, n_trials=1, objects=["cyl:20"], trials_per_object=1, prune_infeasible=False)
    assert open_study("df", st).user_attrs["crawlergrip_config"]["randomization"] is not None
    optimize("dfa", st, n_trials=1, objective=AnalyticObjective(), prune_infeasible=False)
    assert open_study("dfa", st).user_attrs["crawlergrip_config"]["randomization"] is None
    optimize(
        "dfo",
        st,
        n_trials=1,
        objects=["cyl:20"],
        trials_per_object=1,
        prune_infeasible=False,
        randomize=False,
    )
    assert open_study("dfo", st).user_attrs["crawlergrip_config"]["randomization"] is None
