"""Every command that takes ``--design`` reads it the same way: a built-in name, a file, one-line errors."""

from __future__ import annotations

import pytest

from analysis.cli import main
from tendon_model.design import GripperDesign, save_design

BAD = "\n".join(
    f"{k} = {v}" for k, v in dict(l_D=74, l_P=92, l_M=80, r_I=8, R_I=8, R_M=20, k_s=3.1, T_pt=24).items()
)  # r_I = R_I: no room for the IP joint


def _argv(cmd: str, design: str, tmp_path) -> list[str]:
    """``cmd`` with ``--design design`` and whatever else it needs to run (cheaply)."""
    csv = tmp_path / "m.csv"
    csv.write_text("width [mm],T_m [N],grasp_force [N]\n10,100,21\n20,100,21\n30,100,21\n")
    return {
        "design show": ["design", "show", "--design", design],
        "design check": ["design", "check", "--design", design],
        "statics": ["statics", "--design", design, "--json"],
        "simulate": ["simulate", "--design", design, "--object", "cyl:80", "--seed", "0", "--json"],
        "score": ["score", "--design", design, "--objects", "cyl:80", "--trials", "1", "--workers", "1"],
        "sensitivity": ["sensitivity", "--method", "local", "--design", design, "--json"],
        "report": ["report", "--design", design, "--out", str(tmp_path / "r"), "--quick"],
        "calibrate": ["calibrate", "--design", design, "--measurements", str(csv)],
        "export": ["export", "--design", design, "--out", str(tmp_path / "hand.xml")],
    }[cmd]


ALL = [
    "design show",
    "design check",
    "statics",
    "simulate",
    "score",
    "sensitivity",
    "report",
    "calibrate",
    "export",
]
# The commands that finish in about a second: run through with `paper` and with a file.
QUICK = ["design show", "design check", "statics", "simulate", "export"]


@pytest.mark.parametrize("cmd", QUICK)
@pytest.mark.parametrize("form", ["paper", "file"])
def test_a_command_takes_paper_and_a_design_file(cmd, form, tmp_path, capsys):
    design = "paper"
    if form == "file":
        design = str(tmp_path / "d.toml")
        save_design(GripperDesign.paper_optimum(), design)
    assert main(_argv(cmd, design, tmp_path)) == 0, capsys.readouterr().err
    assert "error" not in capsys.readouterr().err


@pytest.mark.parametrize("cmd", ALL)
def test_a_bad_design_file_is_one_line_naming_the_field(cmd, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD)
    assert main(_argv(cmd, str(bad), tmp_path)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("crawlergrip: error: ") and "r_I" in err, err
    assert not (tmp_path / "r" / "report.html").exists() and not (tmp_path / "hand.xml").exists()


@pytest.mark.parametrize("cmd", ALL)
def test_an_unknown_design_name_is_one_line_naming_it(cmd, tmp_path, capsys):
    assert main(_argv(cmd, "papr", tmp_path)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown design 'papr'" in err and "did you mean paper?" in err, err


def test_design_check_takes_paper_like_the_others(capsys):
    assert main(["design", "check", "--design", "paper"]) == 0
    assert capsys.readouterr().out.startswith("ok: paper is a valid design")
    assert main(["design", "check", "paper", "--json"]) == 0
    assert '"valid": true' in capsys.readouterr().out


def test_report_defaults_to_the_paper_design_like_the_others():
    from analysis.cli import build_parser

    assert build_parser("report").parse_args(["report", "--out", "r"]).design == "paper"
