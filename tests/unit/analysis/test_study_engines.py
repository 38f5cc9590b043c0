"""Studies over two engines: the ensemble value, its record, joins and the two-engine re-score."""

from __future__ import annotations

import math

import optuna
import pytest
from analysis_fakes import engine_trial

from analysis import scoring
from analysis.engines import EnsembleScore
from analysis.study import optimize
from analysis.study._objective import CONFIG_ATTR, SimulationObjective
from analysis.study._storage import StudyError
from tendon_model.design import GripperDesign

OBJS = ("box:150x30", "cyl:80")


@pytest.fixture
def fake_engines(monkeypatch):
    monkeypatch.setattr(scoring, "_default_trial_fn", lambda: engine_trial)


def _score(design, engine, seed=0):
    return scoring.score_design(design, list(OBJS), trials=2, seed=seed, engine=engine)


def test_ensemble_value_is_the_smaller_ratio(fake_engines):
    paper = GripperDesign.paper_optimum()
    other = GripperDesign.from_mm(**{**paper.to_mm(), "l_P": 60.0, "l_D": 80.0})
    refs = (_score(paper, "pymunk").score, _score(paper, "mujoco").score)
    obj = SimulationObjective(OBJS, 2, 0, engines=("pymunk", "mujoco"), reference_scores=refs)
    e = obj(other)
    assert isinstance(e, EnsembleScore) and e.engines == ("pymunk", "mujoco")
    rp = _score(other, "pymunk").score / refs[0]
    rm = _score(other, "mujoco").score / refs[1]
    assert e.ratios == pytest.approx({"pymunk": rp, "mujoco": rm})
    assert e.score == pytest.approx(min(rp, rm)) and rp > 1 > rm  # better in one engine only
    assert obj(paper).score == pytest.approx(1.0)
    d = e.to_dict()
    assert set(d["engines"]) == {"pymunk", "mujoco"} and d["score"] == pytest.approx(e.score)


def test_two_engine_study_records_engines_and_refuses_other_ones(fake_engines, tmp_path):
    pytest.importorskip("mujoco")
    storage = f"journal:{tmp_path / 's.journal'}"
    kw = dict(objects=list(OBJS), trials_per_object=2, workers=1, enqueue_paper=True, seed=1)
    optimize("two", storage, n_trials=4, engines=["pymunk", "mujoco"], **kw)
    study = optuna.load_study(study_name="two", storage=_journal(tmp_path / "s.journal"))
    cfg = study.user_attrs[CONFIG_ATTR]
    assert [e["engine"] for e in cfg["engines"]] == ["pymunk", "mujoco"]
    paper = GripperDesign.paper_optimum()
    sd = cfg["eval_seed"]  # the study's scoring seed: the paper is scored on the study's own trials
    assert cfg["engine_reference_scores"] == pytest.approx(
        [_score(paper, "pymunk", sd).score, _score(paper, "mujoco", sd).score]
    )
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    first = min(done, key=lambda t: t.number)
    assert first.user_attrs["origin"] == "paper" and first.value == pytest.approx(1.0)
    for t in done:
        per = t.user_attrs["engine_scores"]
        assert t.value == pytest.approx(min(per["pymunk"]["ratio"], per["mujoco"]["ratio"]))
    with pytest.raises(StudyError, match="engines"):
        optimize("two", storage, n_trials=5, **kw)  # Pymunk alone: not comparable
    with pytest.raises(StudyError, match="engines"):
        optimize("two", storage, n_trials=5, engines=["mujoco", "pymunk"], **kw)


def test_engines_are_checked_before_the_storage(tmp_path):
    from tendon_model.errors import ArgumentError, UnknownKeyError

    storage = f"journal:{tmp_path / 'x.journal'}"
    with pytest.raises(UnknownKeyError, match="engine"):
        optimize("x", storage, n_trials=2, engines=["bullet"], objects=["cyl:80"])
    with pytest.raises(ArgumentError, match="at most once"):
        optimize("x", storage, n_trials=2, engines=["pymunk", "pymunk"], objects=["cyl:80"])
    with pytest.raises(ArgumentError, match="simulation objective"):
        optimize("x", storage, n_trials=2, engines=["pymunk", "mujoco"], objective="analytic")
    assert not (tmp_path / "x.journal").exists()


def _journal(path):
    return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(path)))


def test_ensemble_of_an_invalid_run_has_no_value():
    from analysis.scoring import DesignScore, ObjectScore

    d = GripperDesign.paper_optimum()
    ok = DesignScore(d, [ObjectScore("cyl:80", [0.2], ["pinch"], [None], [0], [{}])], 1, 0)
    bad = DesignScore(d, [ObjectScore("cyl:80", [math.nan], ["invalid"], ["x"], [0], [{}])], 1, 0)
    e = EnsembleScore(("pymunk", "mujoco"), [ok, bad], (1.2, 1.1))
    assert not e.valid and math.isnan(e.score)


def test_two_engine_rescore_names_the_best_smallest_ratio(fake_engines, tmp_path):
    pytest.importorskip("mujoco")
    from analysis.study.rescore import rescore_study

    storage = f"journal:{tmp_path / 'r.journal'}"
    optimize("r", storage, n_trials=6, objects=list(OBJS), trials_per_object=1, workers=1, enqueue_paper=True)
    study = optuna.load_study(study_name="r", storage=_journal(tmp_path / "r.journal"))
    res = rescore_study(study, top=3, trials=2, workers=1, trial_fn=engine_trial, engines="pymunk,mujoco")
    assert res.settings.engines == ["pymunk", "mujoco"]
    n_done = sum(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials)
    assert len(res.designs) == min(3, n_done) >= 2
    for d in res.designs:
        per = d.reference["engines"]
        assert set(per) == {"pymunk", "mujoco"}
        for e in per.values():
            assert e["ratio"] == pytest.approx(e["score"] / e["paper"])
        assert d.reference_score == pytest.approx(min(e["ratio"] for e in per.values()))
    best = res.best
    assert best.reference_score == max(d.reference_score for d in res.designs)
    # The one-engine re-score of the same study is cached apart and has no per-engine entries.
    one = rescore_study(study, top=3, trials=2, workers=1, trial_fn=engine_trial)
    assert one.settings.engines is None and "engines" not in one.designs[0].reference
