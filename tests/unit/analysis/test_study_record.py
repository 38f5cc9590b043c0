"""Tests of analysis.study.record and the optimize / study show commands."""

from __future__ import annotations

import importlib.util
import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from analysis.cli import main
from analysis.study import (
    AnalyticObjective,
    AnalyticScore,
    StudyRecord,
    optimize,
    paper_comparison,
    parameter_effects,
)
from tendon_model.design import GripperDesign


@dataclass(frozen=True)
class MonotoneRM:
    """One "object" whose height is R_M in m times 100: score rises with R_M and with nothing else."""

    def __call__(self, design: GripperDesign) -> AnalyticScore:
        h = 100.0 * design.R_M
        return AnalyticScore(
            design=design,
            objects=[
                {
                    "object": "box:50x10",
                    "mean_lift_height": h,
                    "lift_heights": [h],
                    "outcomes": ["power"],
                    "seeds": [0],
                }
            ],
            seed=0,
            wall_time=0.0,
        )


def test_effects_exact_and_independent():
    rng = np.random.default_rng(0)
    x = rng.random(200)
    y = np.exp(3 * x)  # monotone in x: Spearman rho is exactly 1 (a rank identity)
    eff = {
        e["feature"]: e
        for e in parameter_effects({"x": x, "z": rng.random(200), "mx": -x}, y, n_boot=300, seed=1)
    }
    assert eff["x"]["rho"] == pytest.approx(1.0)
    assert eff["x"]["ci_low"] == pytest.approx(1.0) and eff["x"]["ci_high"] == pytest.approx(1.0)
    assert eff["mx"]["rho"] == pytest.approx(-1.0)
    # an independent feature: the interval covers 0 and is about +-2/sqrt(n) wide (normal approximation)
    z = eff["z"]
    assert z["ci_low"] < 0 < z["ci_high"]
    assert 0.15 < z["ci_high"] - z["ci_low"] < 0.45


def test_effects_too_few_trials_are_nan():
    eff = parameter_effects({"x": np.array([1.0, 2.0])}, np.array([1.0, 2.0]))
    assert math.isnan(eff[0]["rho"])


@pytest.mark.slow
def test_record_finds_the_effect_of_R_M(tmp_path):
    st = f"sqlite:///{tmp_path}/m.db"
    optimize("m", st, n_trials=30, sampler="random", objective=MonotoneRM(), prune_infeasible=False)
    rec = StudyRecord.load("m", st, n_boot=200)
    eff = {e["feature"]: e for e in rec.effects}
    assert eff["R_M"]["rho"] == pytest.approx(1.0)
    assert eff["R_M"] is rec.effects[0] or abs(rec.effects[0]["rho"]) == pytest.approx(1.0)
    assert eff["k_s"]["ci_low"] < 0 < eff["k_s"]["ci_high"]
    assert rec.importances is not None and max(rec.importances, key=rec.importances.get) == "R_M"
    df = rec.to_dataframe()
    assert len(df) == 30 and {"l_D_mm", "k_s_N_per_mm", "T_pt_N", "h_box:50x10_m"} <= set(df.columns)
    best = rec.best
    assert best["value"] == pytest.approx(df["value"].max())
    assert rec.best_params_mm()["R_M"] == pytest.approx(df["R_M_mm"].max())
    h = rec.history()
    assert np.all(np.diff(h["best_so_far"]) >= 0)
    paths = rec.plot(tmp_path / "plots")
    assert [p.name for p in paths] == ["history.png", "importances.png", "effects.png"]
    assert all(p.stat().st_size > 1000 for p in paths)


def test_paper_comparison_of_paper_design():
    c = paper_comparison(GripperDesign.paper_optimum())
    f = c["findings"]
    assert f["R_M_at_upper_bound"]["design"] and f["l_M_at_upper_bound"]["design"]
    assert f["R_I_at_lower_bound"]["design"]
    # Table I: R_I = 8 mm, r_I = 7 mm, so R_I - r_I = 1 mm and 8*sqrt(2) - 7 = 4.31 mm at 90 degrees
    assert f["effective_IP_arm_mm"]["design"]["theta_0"] == pytest.approx(1.0)
    assert f["effective_IP_arm_mm"]["design"]["theta_90deg"] == pytest.approx(8 * math.sqrt(2) - 7)
    rows = {r["parameter"]: r for r in c["table"]}
    assert rows["k_s"]["design"] == pytest.approx(3.1) and rows["r_I"]["upper"] == pytest.approx(7.0)


@pytest.mark.slow  # over 10 s
def test_cli_optimize_then_show_json(tmp_path, capsys):
    st = f"sqlite:///{tmp_path}/c.db"
    assert (
        main(
            [
                "optimize",
                "--study",
                "c",
                "--storage",
                st,
                "--trials",
                "6",
                "--objective",
                "analytic",
                "--enqueue-paper",
                "--no-prune",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["n_complete"] == 6 and out["n_enqueued"] == 1
    assert (
        main(
            [
                "study",
                "show",
                "--study",
                "c",
                "--storage",
                st,
                "--json",
                "--n-boot",
                "50",
                "--plot",
                str(tmp_path / "p"),
            ]
        )
        == 0
    )
    d = json.loads(capsys.readouterr().out)
    assert {
        "n_complete",
        "n_pruned",
        "n_failed",
        "best_value",
        "best_params",
        "importances",
        "effects",
    } <= set(d)
    assert (d["n_complete"], d["n_pruned"], d["n_failed"]) == (6, 0, 0)
    # the analytic objective peaks at the paper's design, which was enqueued
    assert d["best_trial"] == 0
    assert d["best_params"] == pytest.approx(
        {"l_D": 74, "l_P": 92, "l_M": 80, "r_I": 7, "R_I": 8, "R_M": 20, "k_s": 3.1, "T_pt": 24}
    )
    assert (tmp_path / "p" / "history.png").exists()
    assert main(["study", "show", "--study", "c", "--storage", st, "--importance", "none"]) == 0
    text = capsys.readouterr().out
    assert "6 complete" in text and "l_D=74" in text


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["optimize", "--study", "b", "--trials", "3", "--sampler", "bayes"], "unknown sampler 'bayes'"),
        (["optimize", "--study", "b", "--trials", "0"], "n_trials=0"),
        (["optimize", "--study", "b", "--trials", "-2"], "n_trials=-2"),
        (["optimize", "--study", "b", "--trials", "3", "--storage", "nowhere"], "storage 'nowhere'"),
        pytest.param(
            ["optimize", "--study", "b", "--trials", "3", "--storage", "postgresql://u:pw@127.0.0.1:1/x"],
            "cannot open storage",
            marks=pytest.mark.skipif(
                importlib.util.find_spec("psycopg2") is None,
                reason="psycopg2 (PostgreSQL driver) not installed",
            ),
        ),
        (["optimize", "--study", "b", "--trials", "3", "--objective", "magic"], "unknown objective"),
        (["study", "show", "--study", "b", "--storage", "sqlite:///missing.db"], "does not exist"),
    ],
)
def test_cli_bad_input_one_line(tmp_path, monkeypatch, capsys, argv, needle):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and err.startswith("crawlergrip: error:")
    assert "pw@" not in err


def test_cli_show_unknown_study_lists_names(tmp_path, capsys):
    st = f"sqlite:///{tmp_path}/k.db"
    optimize("known", st, n_trials=1, objective=AnalyticObjective(), prune_infeasible=False)
    assert main(["study", "show", "--study", "other", "--storage", st]) == 2
    assert "known" in capsys.readouterr().err


def test_show_prints_lengths_in_mm_only(tmp_path, capsys):
    """Every length study show prints is in mm, the derived R_I - r_I too (ranks do not change)."""
    from analysis.study.record import EFFECT_FEATURES, _features

    assert EFFECT_FEATURES["R_I-r_I"].endswith(", mm")
    paper = GripperDesign.paper_optimum()
    f = _features(
        {k: np.array([getattr(paper, k)]) for k in ("l_D", "l_P", "l_M", "r_I", "R_I", "R_M", "k_s", "T_pt")}
    )
    assert f["R_I-r_I"][0] == pytest.approx(1.0)  # Table I: R_I - r_I = 8 mm - 7 mm
    st = f"sqlite:///{tmp_path}/mm.db"
    optimize("mm", st, n_trials=5, sampler="random", objective=AnalyticObjective(), prune_infeasible=False)
    assert (
        main(["study", "show", "--study", "mm", "--storage", st, "--importance", "none", "--n-boot", "0"])
        == 0
    )
    effects = capsys.readouterr().out.split("effects on the score")[1]
    assert "R_I-r_I" in effects and "extension, mm" in effects
    assert not any(ln.rstrip().endswith(", m") for ln in effects.splitlines())
