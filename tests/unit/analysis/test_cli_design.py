"""``crawlergrip design show`` and ``crawlergrip design check`` through the CLI entry point."""

from __future__ import annotations

import json
import math

import pytest

from analysis.cli import main
from tendon_model.design import GripperDesign, save_design

PAPER = GripperDesign.paper_optimum()


def test_show_paper_table(capsys):
    assert main(["design", "show"]) == 0
    out = capsys.readouterr().out
    assert "inside the paper's design space (Table I): yes" in out
    assert "l_D                74" in out
    assert "T_switch_bc" in out and "86" in out  # 24 N + 3.1 N/mm * 20 mm


def test_show_json_derived_values_by_hand(capsys):
    assert main(["design", "show", "--design", "paper", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["in_design_space"] is True
    assert data["design_mm"]["R_M"] == pytest.approx(20.0)
    d = data["derived"]
    s = math.sqrt(1 + math.sin(2 * math.pi / 3))
    # paper optimum: R_M = 20, r_M = 19, R_I = 8, r_I = 7 (mm); T_pt = 24 N, k_s = 3.1 N/mm, x_max = 20 mm
    assert d["r_M"]["value"] == pytest.approx(19.0)
    assert d["arm_MP1"]["value"] == pytest.approx(39.0)
    assert d["arm_IP1"]["value"] == pytest.approx(8 * s - 7)
    assert d["arm_MP2_Tm"]["value"] == pytest.approx(20.0)
    assert d["arm_IP2_Tm"]["value"] == pytest.approx(8 * s)
    assert d["arm_MP2_Ts"]["value"] == pytest.approx(19.0)
    assert d["arm_IP2_Ts"]["value"] == pytest.approx(-7.0)
    assert d["T_switch_ab"]["value"] == pytest.approx(24.0)
    assert d["T_switch_bc"]["value"] == pytest.approx(86.0)
    assert d["initial_aperture"]["value"] == pytest.approx(80 + 2 * 92 * math.cos(math.pi / 6) - 16)
    assert d["x_ofs"]["value"] == pytest.approx(-7 * 2 * math.pi / 3)


def test_show_file_outside_design_space(tmp_path, capsys):
    p = tmp_path / "long.toml"
    save_design(PAPER.replace(l_D=0.09), p)
    assert main(["design", "show", "--design", str(p)]) == 0
    out = capsys.readouterr().out
    assert "inside the paper's design space (Table I): no; l_D=90 mm outside [40, 80] mm" in out


def test_check_ok(tmp_path, capsys):
    p = tmp_path / "d.json"
    save_design(PAPER, p)
    assert main(["design", "check", str(p)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("ok: ") and "inside the paper's design space" in out


@pytest.mark.parametrize(
    "text, match",
    [
        ("l_D = = 1", "must be valid TOML"),
        (
            "\n".join(
                f"{k} = {v}"
                for k, v in dict(l_D=74, l_P=92, l_M=80, r_I=8, R_I=8, R_M=20, k_s=3.1, T_pt=24).items()
            ),
            "r_I",
        ),
        ("l_D = 74\nbogus = 2", "unknown design field 'bogus'"),
    ],
)
def test_check_bad_file_one_line_exit_2(tmp_path, capsys, text, match):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    assert main(["design", "check", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("crawlergrip: error: ") and match in err


def test_check_missing_file_and_unknown_design(capsys):
    assert main(["design", "check", "/nonexistent/x.toml"]) == 2
    assert "design file not found" in capsys.readouterr().err
    assert main(["design", "show", "--design", "nonsense"]) == 2
    assert "unknown design 'nonsense'" in capsys.readouterr().err
