"""The command line's conventions: --version, --json, --workers, choices in --help, wording, progress."""

from __future__ import annotations

import io
import json
import sys
from pathlib import Path

import pytest

from analysis.batch import default_workers
from analysis.cli import build_parser, main, resolve_workers, suggest
from tendon_model.design import GripperDesign, save_design

PAPER = GripperDesign.paper_optimum()


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def _help(capsys, argv: list[str]) -> str:
    with pytest.raises(SystemExit) as e:
        main([*argv, "--help"])
    assert e.value.code == 0
    return capsys.readouterr().out


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    out = capsys.readouterr().out.strip()
    assert out.startswith("crawlergrip ") and len(out.split()) == 2


@pytest.mark.parametrize(
    "argv, flag, choices",
    [
        (["sensitivity"], "--method", "{sobol,morris,local,friction}"),
        (["screen"], "--method", "{sobol,lhs}"),
        (["optimize"], "--sampler", "{tpe,cmaes,random,nsga2}"),
        (["optimize"], "--pruner", "{none,sha,hyperband}"),
        (["study", "show"], "--importance", "{fanova,mdi,ped-anova,none}"),
    ],
)
def test_help_lists_the_choices(capsys, argv, flag, choices):
    assert f"{flag} {choices}" in _help(capsys, argv)


def test_study_help_names_itself(capsys):
    text = _help(capsys, ["study"])
    assert "crawlergrip study show:" not in text and "crawlergrip study ACTION" in text
    assert "crawlergrip study show:" in _help(capsys, ["study", "show"])


def test_workers_default_is_all_cores_everywhere():
    parser = build_parser()
    for argv in (
        ["score"],
        ["screen", "--samples", "8"],
        ["sensitivity"],
        ["optimize", "--study", "s", "--trials", "1"],
        ["study", "show", "--study", "s"],
        ["report", "--design", "paper", "--out", "r"],
    ):
        assert parser.parse_args(argv).workers is None, argv
    assert resolve_workers(None) == default_workers()
    assert resolve_workers(None, tasks=1) == 1
    assert resolve_workers(3) == 3


def test_report_passes_all_cores_and_prints_json(tmp_path, capsys, monkeypatch):
    import analysis.report as R

    seen = {}

    def fake_build(design, out, **kw):
        seen.update(kw)
        return R.ReportPaths(
            html=Path(out) / "report.html",
            pdf=Path(out) / "report.pdf",
            seconds=1.5,
            sections={"parameters": "ok", "study": "skipped"},
        )

    monkeypatch.setattr(R, "build_report", fake_build)
    assert main(["report", "--design", "paper", "--out", str(tmp_path), "--json"]) == 0
    cap = capsys.readouterr()
    body = json.loads(cap.out)
    assert body["html"].endswith("report.html") and body["sections"]["study"] == "skipped"
    assert body["complete"] is True
    assert seen["workers"] == default_workers() and seen["progress"] is None
    assert cap.err.startswith("crawlergrip report: done, report of paper")


def test_report_best_without_study_reads_well(tmp_path, capsys):
    assert main(["report", "--design", "best", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "violates" not in err and "--design best needs a study" in err and "--study NAME" in err


def test_design_check_wording_and_json(tmp_path, capsys):
    p = tmp_path / "long.toml"
    save_design(PAPER.replace(l_D=0.09), p)
    assert main(["design", "check", str(p)]) == 0
    out = capsys.readouterr().out
    assert "valid but" not in out and out.count("valid") == 1
    assert "is a valid design, outside the paper's design space (Table I): l_D=90 mm" in out
    assert main(["design", "check", str(p), "--json"]) == 0
    body = json.loads(capsys.readouterr().out)
    assert body["valid"] is True and body["in_design_space"] is False
    assert body["design_mm"]["l_D"] == pytest.approx(90.0) and body["violations"]


def test_unknown_field_suggests_the_right_case(tmp_path, capsys):
    p = tmp_path / "typo.toml"
    p.write_text("units = 'mm'\n[design]\nl_d = 70.0\n")
    assert main(["design", "check", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown design field 'l_d'" in err and "did you mean l_D?" in err


def test_suggest():
    assert suggest("l_d", ("l_D", "l_P")) == "l_D"
    assert suggest("grasp_force_mn", ("grasp_force_min", "aperture_rest")) == "grasp_force_min"
    assert suggest("zzz", ("l_D",)) is None


def test_screen_runs_without_out(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["screen", "--samples", "8", "--top", "1"]) == 0
    cap = capsys.readouterr()
    assert "table not written (give --out FILE to keep it)" in cap.out
    assert list(tmp_path.iterdir()) == []
    assert cap.err.strip() == cap.err.strip().splitlines()[-1]  # one summary line, no bar off a terminal
    assert cap.err.startswith("crawlergrip screen: done, 8 designs in ")


@pytest.mark.slow
def test_sensitivity_plot_says_where(tmp_path, capsys):
    png = tmp_path / "local.png"
    assert main(["sensitivity", "--method", "local", "--plot", str(png), "--json"]) == 0
    cap = capsys.readouterr()
    json.loads(cap.out)  # stdout stays JSON
    assert f"plot written to {png}" in cap.err and png.exists()


def test_statics_lines_are_short_and_name_no_constants(capsys):
    assert main(["statics"]) == 0
    out = capsys.readouterr().out
    assert "METRIC_WIDTHS" not in out and "STOPPER_CONTACT_FRACTION" not in out
    assert max(len(line) for line in out.splitlines()) <= 110
    assert "8, 20, 50, 80, 150 mm" in " ".join(out.split())  # written out, maybe wrapped


def test_score_progress_only_on_a_terminal(capsys, monkeypatch):
    argv = ["score", "--trials", "1", "--workers", "1", "--objects", "cyl:20"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert err.splitlines() == [err.strip()] and err.startswith("crawlergrip score: done, 1 trials")
    tty = _Terminal()
    monkeypatch.setattr(sys, "stderr", tty)
    assert main(argv) == 0
    assert "trials: " in tty.getvalue() and "\r" in tty.getvalue()  # the bar
    tty2 = _Terminal()
    monkeypatch.setattr(sys, "stderr", tty2)
    assert main([*argv, "--quiet"]) == 0
    assert tty2.getvalue().startswith("crawlergrip score: done")  # quiet: the summary line alone


def test_optimize_shows_trials_on_a_terminal(monkeypatch, capsys):
    tty = _Terminal()
    monkeypatch.setattr(sys, "stderr", tty)
    argv = ["optimize", "--study", "p", "--storage", ":memory:", "--trials", "3", "--objective", "analytic"]
    assert main(argv) == 0
    text = tty.getvalue()
    assert "trials:" in text and "3/3" in text
    assert text.rstrip().splitlines()[-1].startswith("crawlergrip optimize: done, study p: ")
    assert "of budget 3 on 1 worker(s)" in text


def test_calibrate_has_quiet_and_a_closing_line(capsys):
    example = Path(__file__).resolve().parents[3] / "examples" / "friction" / "fig7_illustrative.csv"
    argv = ["calibrate", "--design", "paper", "--measurements", str(example), "--fit", "mu_t"]
    assert main([*argv, "--json", "--quiet"]) == 0
    out = capsys.readouterr()
    assert list(json.loads(out.out)["fitted"]) == ["mu_t"]  # stdout stays pure JSON
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("crawlergrip calibrate: done, mu_t fitted to ")


def test_report_refuses_a_bad_measurement_file_before_any_work(tmp_path, capsys):
    bad = tmp_path / "m.csv"
    bad.write_text("width [mm],nonsense [N]\n10,20\n")
    argv = ["report", "--design", "paper", "--out", str(tmp_path / "r"), "--measurements", str(bad)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("crawlergrip: error:")
    assert not (tmp_path / "r" / "report.html").exists()
