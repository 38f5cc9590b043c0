"""``crawlergrip statics`` through the CLI entry point."""

from __future__ import annotations

import json
import math

import pytest

from analysis.cli import main
from tendon_model.design import GripperDesign, save_design
from tendon_model.statics import METRICS


def test_table_lists_every_metric_with_units(capsys):
    assert main(["statics"]) == 0
    out = capsys.readouterr().out
    for name in METRICS:
        assert name in out
    # Hand values from SPEC for the paper design: switches at T_pt = 24 N and T_pt + k_s*x_max = 86 N,
    # rest aperture l_M + 2*l_P*cos(pi/6) - t = 223.3 mm.
    assert "T_switch_b                         24 N" in out
    assert "T_switch_c                         86 N" in out
    assert "aperture_rest                   223.3 mm" in out
    assert "width  150.0 mm" in out


def test_json_is_si_and_parseable(capsys, tmp_path):
    assert main(["statics", "--json", "--tension", "50"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["T_max_N"] == 50.0
    m = data["metrics"]
    assert set(m) == set(METRICS)
    rest = 0.080 + 2 * 0.092 * math.cos(math.pi / 6) - 0.016
    assert m["aperture_rest"]["value"] == pytest.approx(rest)
    assert m["switch_margin"]["value"] == pytest.approx(50.0 - 86.0)
    assert m["ip_flexion_onset_tension"]["value"] == "inf"
    assert len(data["parallel_grasp"]) == 5


@pytest.mark.slow
def test_design_file_and_plot(tmp_path, capsys):
    f = tmp_path / "d.toml"
    save_design(GripperDesign.paper_optimum(l_P=0.070), f)
    png = tmp_path / "statics.png"
    assert main(["statics", "--design", str(f), "--plot", str(png)]) == 0
    assert png.exists() and png.stat().st_size > 10_000
    assert "plot written" in capsys.readouterr().err  # stderr: stdout stays clean for --json


def test_bad_tension_is_one_line_error(capsys):
    assert main(["statics", "--tension", "-5"]) == 2
    err = capsys.readouterr().err
    assert "tension" in err and err.count("\n") == 1


@pytest.mark.parametrize("tension", ["1e9", "1000.5"])
def test_tension_above_ten_times_t_max_is_refused_naming_the_bound(tension, capsys):
    assert main(["statics", "--tension", tension]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--tension" in err
    assert "must be <= 1000 N" in err and "T_max = 100 N" in err


def test_tension_on_the_bound_is_accepted(capsys):
    assert main(["statics", "--json", "--tension", "1000"]) == 0
    assert json.loads(capsys.readouterr().out)["T_max_N"] == 1000


@pytest.mark.slow
def test_box_reach_is_printed_and_in_the_json(capsys, tmp_path):
    # Reference: tendon_model.statics.box_reach; a 40 mm DP brings the 150x30 box within reach.
    from tendon_model.statics import box_reach

    f = tmp_path / "short.toml"
    d = GripperDesign.paper_optimum(l_D=0.04)
    save_design(d, f)
    assert main(["statics", "--design", str(f), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["box_reach"]
    ref = box_reach(d)
    assert [r["box"] for r in rows] == ["box:50x10", "box:50x30", "box:150x10", "box:150x30"]
    assert [r["reachable"] for r in rows] == list(ref.reachable) and rows[3]["reachable"]
    assert rows[3]["rise_needed_mm"] == pytest.approx(1e3 * ref.rise_needed[3])
    assert main(["statics", "--design", str(f)]) == 0
    out = capsys.readouterr().out
    assert "box:150x30" in out and "reachable: yes" in out and "reachable: no, no lateral balance" in out
