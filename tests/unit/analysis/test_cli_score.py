"""The score, screen and sensitivity commands: JSON shape, exit codes, one-line errors."""

from __future__ import annotations

import json

import pytest
from analysis_fakes import toy_metrics, toy_trial

from analysis import scoring, screening
from analysis.cli import main


@pytest.fixture
def fake_sim(monkeypatch):
    monkeypatch.setattr(scoring, "_default_trial_fn", lambda: toy_trial)


@pytest.fixture
def fake_statics(monkeypatch):
    monkeypatch.setattr(screening.metrics, "default_metrics_fn", lambda: toy_metrics)


def _one_line_error(capsys, argv, *needles):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("crawlergrip: error:")
    for n in needles:
        assert n in err[0]


def test_score_json_shape(fake_sim, capsys):
    assert (
        main(
            [
                "score",
                "--design",
                "paper",
                "--trials",
                "2",
                "--workers",
                "1",
                "--json",
                "--objects",
                "box:50x10,cyl:20",
                "--no-progress",
            ]
        )
        == 0
    )
    js = json.loads(capsys.readouterr().out)
    assert isinstance(js["score"], float)
    assert [o["object"] for o in js["objects"]] == ["box:50x10", "cyl:20"]
    for o in js["objects"]:
        assert 0 < o["mean_lift_height"] < 3.0  # m, the toy gives 5 l_D + [0, 0.1)
        assert len(o["outcomes"]) == 2


def test_score_text(fake_sim, capsys):
    assert main(["score", "--trials", "1", "--workers", "1", "--objects", "cyl:20", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "score (eq. 11" in out and "cyl:20" in out


@pytest.mark.parametrize(
    "argv, needles",
    [
        (["score", "--objects", "sphere:20"], ["object kind", "sphere"]),
        (["score", "--objects", "box:50"], ["box:WxT"]),
        (["score", "--trials", "0"], ["trials"]),
        (["score", "--design", "nosuch"], ["unknown design", "paper"]),
        (["score", "--workers", "0"], ["workers"]),
    ],
)
def test_score_bad_input(fake_sim, capsys, argv, needles):
    _one_line_error(capsys, argv, *needles)


def test_screen_json_and_file(fake_statics, tmp_path, capsys):
    out = tmp_path / "s.csv"
    assert (
        main(
            [
                "screen",
                "--samples",
                "256",
                "--seed",
                "1",
                "--out",
                str(out),
                "--json",
                "--top",
                "3",
                "--no-progress",
            ]
        )
        == 0
    )
    js = json.loads(capsys.readouterr().out)
    assert js["n"] == 256 and len(js["top"]) == 3 and js["top"][0]["rank"] == 1
    assert out.exists() and (tmp_path / "s.csv.meta.json").exists()
    assert set(js["failures"]) == set(screening.RULE_NAMES)


@pytest.mark.parametrize(
    "argv, needles",
    [
        (["screen", "--samples", "-5", "--out", "x.csv"], ["samples"]),
        (["screen", "--samples", "8", "--out", "x.txt"], [".csv"]),
        (["screen", "--samples", "8", "--out", "x.csv", "--method", "grid"], ["sampling method"]),
    ],
)
def test_screen_bad_input(fake_statics, capsys, argv, needles):
    _one_line_error(capsys, argv, *needles)


@pytest.mark.parametrize(
    "argv, needles",
    [
        (["sensitivity", "--method", "sobol", "--metric", "nope"], ["unknown metric", "grasp_force_min"]),
        (["sensitivity", "--method", "sobol", "--samples", "-4"], ["samples"]),
        (["sensitivity", "--method", "fast"], ["sensitivity method"]),
        (["sensitivity", "--method", "sobol", "--target", "score"], ["morris"]),
    ],
)
def test_sensitivity_bad_input(capsys, argv, needles):
    _one_line_error(capsys, argv, *needles)


@pytest.mark.slow
def test_score_json_with_the_simulator(capsys):
    assert (
        main(
            [
                "score",
                "--objects",
                "cyl:20,box:50x30",
                "--trials",
                "1",
                "--workers",
                "1",
                "--json",
                "--no-progress",
            ]
        )
        == 0
    )
    js = json.loads(capsys.readouterr().out)
    assert [o["object"] for o in js["objects"]] == ["cyl:20", "box:50x30"]
    for o in js["objects"]:
        assert o["outcomes"][0] in {"power", "pinch", "ejected", "dropped", "invalid"}
        assert o["mean_lift_height"] is None or 0.0 <= o["mean_lift_height"] <= js["protocol"]["lift_cap"]
    assert js["valid"] == (js["score"] is not None)


def test_screen_with_the_statics(tmp_path, capsys):
    out = tmp_path / "s.parquet"
    assert main(["screen", "--samples", "128", "--out", str(out), "--top", "2", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "feasible" in text and "failures per rule" in text and out.exists()


@pytest.mark.parametrize("method", ["sobol", "morris", "local"])
def test_sensitivity_json_and_plot(method, tmp_path, capsys):
    png = tmp_path / "s.png"
    argv = [
        "sensitivity",
        "--method",
        method,
        "--metric",
        "grasp_force_min",
        "--metric",
        "T_switch_c",
        "--json",
        "--plot",
        str(png),
    ]
    if method != "local":
        argv += ["--samples", "16"]
    assert main(argv) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["method"] == method and png.stat().st_size > 1000
    if method == "local":
        assert js["metrics"] == ["grasp_force_min", "T_switch_c"]
        assert js["derivative_method"] == ["symbolic", "symbolic"]
    else:
        assert js["outputs"] == ["grasp_force_min", "T_switch_c"] and len(js["parameters"]) == 8


# -- review fixes: infinite metrics, help text, output paths, file-system errors -------------------------


def test_local_sensitivity_of_an_infinite_metric_is_reported_as_not_defined(capsys):
    """At the paper design the IP never flexes under T_max: ip_flexion_onset_tension is inf."""
    argv = [
        "sensitivity",
        "--method",
        "local",
        "--metric",
        "ip_flexion_onset_tension",
        "--metric",
        "T_switch_c",
    ]
    assert main([*argv, "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["values"][0] is None and all(v is None for v in js["elasticity"][0])
    assert js["notes"] == {"ip_flexion_onset_tension": "not defined (metric is infinite)"}
    assert main(argv) == 0
    out = capsys.readouterr().out
    row = [ln for ln in out.splitlines() if ln.startswith("ip_flexion_onset_tension")]
    assert row == ["ip_flexion_onset_tension  not defined (metric is infinite)"]
    assert "NaN" not in out and "nan" not in out
    # T_switch_c = T_pt + k_s x_max is finite: its row is printed with numbers (d ln T / d ln T_pt > 0)
    assert any(ln.startswith("T_switch_c") and "not defined" not in ln for ln in out.splitlines())


@pytest.mark.parametrize(
    "command", ["score", "screen", "sensitivity", "optimize", "study", "statics", "design"]
)
def test_help_description_has_no_stray_backquotes(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = capsys.readouterr().out
    assert "`" not in out
    assert f"crawlergrip {command}" in out.split("\n\n")[1]  # the description paragraph names the command


def _count_trials(monkeypatch):
    calls = []

    def counted(*a, **k):
        calls.append(1)
        return toy_trial(*a, **k)

    monkeypatch.setattr(scoring, "_default_trial_fn", lambda: counted)
    return calls


@pytest.mark.parametrize(
    "where, needles",
    [
        ("missing/s.json", ["--out", "does not exist"]),
        (".", ["--out", "is a folder"]),
    ],
)
def test_score_out_checked_before_simulating(where, needles, tmp_path, monkeypatch, capsys):
    calls = _count_trials(monkeypatch)
    _one_line_error(
        capsys,
        [
            "score",
            "--trials",
            "1",
            "--workers",
            "1",
            "--objects",
            "cyl:20",
            "--no-progress",
            "--out",
            str(tmp_path / where),
        ],
        *needles,
    )
    assert calls == []  # nothing was simulated


def test_score_out_is_written(tmp_path, monkeypatch, capsys):
    _count_trials(monkeypatch)
    out = tmp_path / "s.json"
    assert (
        main(
            [
                "score",
                "--trials",
                "1",
                "--workers",
                "1",
                "--objects",
                "cyl:20",
                "--no-progress",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert json.loads(out.read_text())["trials"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]


def test_screen_out_checked_before_screening(tmp_path, monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(screening.metrics, "default_metrics_fn", lambda: calls.append(1) or toy_metrics)
    _one_line_error(
        capsys,
        ["screen", "--samples", "8", "--out", str(tmp_path / "nope" / "s.csv")],
        "--out",
        "does not exist",
    )
    (tmp_path / "d.csv").mkdir()
    _one_line_error(capsys, ["screen", "--samples", "8", "--out", str(tmp_path / "d.csv")], "is a folder")
    assert calls == []


def test_report_out_that_is_a_file_is_refused_first(tmp_path, monkeypatch, capsys):
    import analysis.report as report

    monkeypatch.setattr(report, "build_report", lambda *a, **k: pytest.fail("report was built"))
    f = tmp_path / "out"
    f.write_text("")
    _one_line_error(capsys, ["report", "--design", "paper", "--out", str(f)], "--out", "is a file")


@pytest.mark.parametrize(
    "make_error, words",
    [
        (lambda p: IsADirectoryError(21, "Is a directory", str(p)), ["Is a directory", "x.json"]),
        (lambda p: FileExistsError(17, "File exists", str(p)), ["File exists", "x.json"]),
        (lambda p: PermissionError(13, "Permission denied", str(p)), ["Permission denied", "x.json"]),
        (lambda p: OSError(28, "No space left on device"), ["No space left on device"]),
    ],
)
def test_file_system_errors_are_one_line(make_error, words, tmp_path, monkeypatch, capsys):
    def fail(*a, **k):
        raise make_error(tmp_path / "x.json")

    monkeypatch.setattr(scoring, "score_design", fail)
    _one_line_error(capsys, ["score", "--trials", "1", "--workers", "1", "--no-progress"], *words)
