"""Arguments and outputs are checked before any work: no storage is opened, no study is left behind."""

from __future__ import annotations

import argparse
import json
import math

import pytest

from analysis.cli import main
from analysis.study import AnalyticObjective, optimize
from tendon_model.errors import CrawlergripError


def _one_line(capsys, argv, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("crawlergrip: error: "), err
    for w in words:
        assert w in err, err
    return err


def _opt(tmp_path, *extra):
    db = tmp_path / "s.db"
    return db, ["optimize", "--study", "s", "--storage", f"sqlite:///{db}", "--trials", "2", *extra]


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--objects", "cyl:-3"], ["cyl:-3", "> 0 mm"]),
        (["--objects", "box:500x10"], ["box:500x10 is 500 mm wide", "any design in the search box"]),
        (["--objects", "box:50x10,sphere:3"], ["unknown object kind"]),
        (["--heartbeat", "-5"], ["--heartbeat=-5", "0 (off)"]),
        (["--heartbeat", "100000"], ["--heartbeat=100000"]),
        (["--stale-after", "-1"], ["--stale-after=-1.0", "> 0"]),
        (["--objective", "analytic", "--analytic-delay", "nan"], ["--analytic-delay=nan"]),
        (["--objective", "analytic", "--analytic-delay", "-1"], ["--analytic-delay=-1.0"]),
        (["--workers", "24"], ["--workers=24", "--oversubscribe"]),
        (["--workers", "0"], ["--workers=0"]),
        (["--timeout", "inf"], ["--timeout=inf"]),
        (["--warm-start-k", "-1"], ["--warm-start-k=-1"]),
    ],
)
def test_bad_arguments_open_no_storage(tmp_path, capsys, extra, words):
    db, argv = _opt(tmp_path, *extra)
    _one_line(capsys, argv, *words)
    assert not db.exists()  # nothing was written: no study whose settings are then fixed


@pytest.mark.parametrize(
    "content, words",
    [
        (
            '[{"l_D": 500, "l_P": 92, "l_M": 80, "r_I": 7, "R_I": 8, "R_M": 20, "k_s": 3.1, "T_pt": 24}]',
            ["l_D"],
        ),
        ('[{"l_D": "74"}]', ["not a string"]),
        ("[" * 50_000, ["warm-start file"]),
        ("42", ["must hold a list of designs"]),
    ],
)
def test_bad_warm_start_leaves_no_empty_study(tmp_path, capsys, content, words):
    ws = tmp_path / "ws.json"
    ws.write_text(content)
    db, argv = _opt(tmp_path, "--objective", "analytic", "--warm-start", str(ws))
    _one_line(capsys, argv, *words)
    assert not db.exists()


def test_missing_warm_start_file_leaves_no_study(tmp_path, capsys):
    db, argv = _opt(tmp_path, "--objective", "analytic", "--warm-start", str(tmp_path / "none.json"))
    _one_line(capsys, argv, "warm-start file not found")
    assert not db.exists()


def test_oversubscribe_allows_more_workers_than_cores():
    from analysis.batch import default_workers
    from analysis.cli.optimize_cmd import _check_flags

    ns = dict(heartbeat=30, analytic_delay=0.0, stale_after=None, timeout=None, warm_start_k=10)
    many = default_workers() + 1
    with pytest.raises(CrawlergripError, match="--oversubscribe"):
        _check_flags(argparse.Namespace(workers=many, oversubscribe=False, **ns))
    _check_flags(argparse.Namespace(workers=many, oversubscribe=True, **ns))
    _check_flags(argparse.Namespace(workers=1, oversubscribe=False, **{**ns, "heartbeat": 0}))  # 0: off


@pytest.mark.parametrize(
    "kw",
    [
        dict(objects=["cyl:-3"]),
        dict(objects="box:50x10"),
        dict(heartbeat_interval=-5),
        dict(heartbeat_interval=0),
        dict(grace_period=0),
        dict(stale_after=-1.0),
        dict(stale_after=math.nan),
        dict(warm_start=[object()]),
    ],
)
def test_api_checks_before_storage(tmp_path, kw):
    db = tmp_path / "a.db"
    with pytest.raises(CrawlergripError):
        optimize("a", f"sqlite:///{db}", n_trials=1, objective="analytic", prune_infeasible=False, **kw)
    assert not db.exists()


@pytest.mark.parametrize("kw", [dict(delay_s=math.nan), dict(delay_s=-1.0), dict(noise=-0.1), dict(trials=0)])
def test_analytic_objective_checks_its_fields(kw):
    with pytest.raises(CrawlergripError):
        AnalyticObjective(**kw)


@pytest.mark.slow  # over 10 s
def test_good_run_still_works(tmp_path, capsys):
    db, argv = _opt(
        tmp_path, "--objective", "analytic", "--no-prune", "--objects", "box:50x10,cyl:20", "--json"
    )
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["n_complete"] == 2


def _no_work(monkeypatch, target, name):
    monkeypatch.setattr(target, name, lambda *a, **k: pytest.fail(f"{name} ran before the output check"))


def test_statics_plot_checked_first(tmp_path, capsys, monkeypatch):
    import analysis.cli.statics_cmd as cmd

    _no_work(monkeypatch, cmd, "statics_report")
    _one_line(capsys, ["statics", "--plot", str(tmp_path / "x.txt")], "--plot", "unknown image format")
    _one_line(capsys, ["statics", "--plot", str(tmp_path / "no" / "x.png")], "--plot", "does not exist")


def test_sensitivity_outputs_checked_first(tmp_path, capsys, monkeypatch):
    import analysis.sensitivity as S

    for name in ("sobol_indices", "morris", "score_morris", "local_sensitivity"):
        _no_work(monkeypatch, S, name)
    _one_line(capsys, ["sensitivity", "--plot", str(tmp_path / "s.xyz")], "--plot", "unknown image format")
    argv = ["sensitivity", "--method", "morris", "--target", "score", "--out", str(tmp_path / "s.json")]
    _one_line(capsys, argv, "--out", ".csv")
    argv[-1] = str(tmp_path / "missing" / "s.csv")
    _one_line(capsys, argv, "--out", "does not exist")


def test_study_show_plot_checked_first(tmp_path, capsys, monkeypatch):
    import analysis.study._storage as storage_mod

    _no_work(monkeypatch, storage_mod, "resolve_storage")
    f = tmp_path / "file"
    f.write_text("")
    argv = ["study", "show", "--study", "s", "--storage", f"sqlite:///{tmp_path}/s.db", "--plot", str(f)]
    _one_line(capsys, argv, "--plot", "is a file")


def test_simulate_and_score_refuse_an_object_wider_than_the_hand(capsys, monkeypatch):
    import analysis.scoring as scoring
    import planar_sim.trial as trial

    _no_work(monkeypatch, trial, "run_trial")
    _no_work(monkeypatch, scoring, "score_design")
    _one_line(capsys, ["simulate", "--object", "box:500x10"], "500 mm wide", "223.3 mm")
    _one_line(capsys, ["score", "--objects", "cyl:20,cyl:300", "--trials", "1"], "cyl:300 is 300 mm wide")
