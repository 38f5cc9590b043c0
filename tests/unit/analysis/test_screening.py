"""Screening: sampling, feasibility rules, ranking, results on disk."""

from __future__ import annotations

import json

import numpy as np
import pytest
from analysis_fakes import toy_metrics

from analysis.screening import (
    RULE_NAMES,
    FeasibilityRules,
    QuasiStaticObjective,
    ScreeningResult,
    refine,
    screen,
    smooth_objective,
)
from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign
from tendon_model.errors import ArgumentError, CrawlergripError
from tendon_model.statics import casadi_statics

PAPER = GripperDesign.paper_optimum()


def _metrics(**over):
    base = {
        "grasp_force_min": 25.0,
        "grasp_force_flatness": 0.8,
        "aperture_rest": 0.2,
        "T_switch_b": 24.0,
        "T_switch_c": 86.0,
        "ejection_free_fraction": 0.9,
        "draw_in_band_width": 30.0,
    }
    base.update(over)
    return {k: np.array([v]) for k, v in base.items()}


@pytest.mark.parametrize(
    "over, failed",
    [
        ({}, []),
        ({"grasp_force_min": 19.9}, ["grasp_force"]),
        ({"aperture_rest": 0.159}, ["aperture"]),  # 150 mm + 10 mm clearance needed
        ({"T_switch_c": 100.0}, ["switch_range"]),  # must be strictly inside T_max = 100 N
        ({"T_switch_b": 90.0, "T_switch_c": 80.0}, ["switch_range"]),
        ({"ejection_free_fraction": 0.2}, ["no_ejection"]),
        ({"draw_in_band_width": 0.0}, ["crawler_band"]),
        ({"grasp_force_min": np.nan}, ["grasp_force"]),  # unknown never passes
        ({"grasp_force_min": 5.0, "draw_in_band_width": 0.0}, ["grasp_force", "crawler_band"]),
    ],
)
def test_rules_flag_what_they_should(over, failed):
    ok = FeasibilityRules().evaluate(_metrics(**over), 100.0)
    assert list(ok) == list(RULE_NAMES)
    assert [r for r in RULE_NAMES if not ok[r][0]] == failed


def test_check_on_hand_made_designs():
    rules = FeasibilityRules()
    assert rules.check(PAPER, metrics_fn=toy_metrics) == []
    # T_switch_c = T_pt + k_s * x_max = 24 N + 5 N/mm * 20 mm = 124 N > T_max
    assert rules.check(PAPER.replace(k_s=5000.0), metrics_fn=toy_metrics) == ["switch_range"]
    # a short, narrow hand: l_M + 2 l_P cos 30 deg - 2 * 16 mm = 40 + 103.9 - 32 = 112 mm < 160 mm
    small = PAPER.replace(l_P=0.060, l_M=0.040)
    assert "aperture" in rules.check(small, metrics_fn=toy_metrics)


def test_rules_validate_thresholds():
    with pytest.raises(ArgumentError, match="min_ejection_free_fraction"):
        FeasibilityRules(min_ejection_free_fraction=1.5)
    with pytest.raises(ArgumentError, match="min_grasp_force"):
        FeasibilityRules(min_grasp_force=-1.0)
    with pytest.raises(ArgumentError, match="F_ref"):
        QuasiStaticObjective(F_ref=0.0)


def test_screen_ranks_feasible_designs_and_is_seeded(tmp_path):
    r = screen(512, seed=3, metrics_fn=toy_metrics)
    r2 = screen(512, seed=3, metrics_fn=toy_metrics)
    np.testing.assert_array_equal(r.X, r2.X)
    assert r.n == 512 and 0 < r.feasible.sum() < 512
    # r_I's dependent bound holds for every sample
    assert np.all(r.X[:, 3] <= r.X[:, 4] - DESIGN_SPACE.delta + 1e-15)
    J = r.objective[r.order]
    assert np.all(np.diff(J) <= 0) and np.all(np.isfinite(J))
    assert np.all(np.isnan(r.objective[~r.feasible]))
    top = r.top(5)
    assert len(top) == 5 and all(isinstance(d, GripperDesign) for d in top)
    best = top[0]
    m = toy_metrics(DesignBatch.from_designs([best]))
    assert QuasiStaticObjective()(m, 100.0)[0] == pytest.approx(J[0])
    assert FeasibilityRules().check(best, metrics_fn=toy_metrics) == []
    df = r.to_dataframe()
    assert (df["rank"] > 0).sum() == r.feasible.sum()
    bad = df[~df["feasible"]].iloc[0]
    assert bad["failed"] and all(name in RULE_NAMES for name in bad["failed"].split(";"))
    for suffix in (".csv", ".parquet"):
        p = r.save(tmp_path / f"screen{suffix}")
        back = ScreeningResult.load(p)
        np.testing.assert_allclose(back.X, r.X)
        np.testing.assert_array_equal(back.order, r.order)
        assert back.seed == 3


def test_screen_lhs_and_bad_input():
    r = screen(64, seed=1, method="lhs", metrics_fn=toy_metrics)
    assert r.n == 64
    with pytest.raises(ArgumentError, match="samples"):
        screen(-5, metrics_fn=toy_metrics)
    with pytest.raises(ArgumentError, match="seed"):
        screen(8, seed=-1, metrics_fn=toy_metrics)
    with pytest.raises(ArgumentError, match="k"):
        r.top(-1)
    with pytest.raises(ValueError, match="sampling method"):
        screen(8, method="grid", metrics_fn=toy_metrics)


def test_screening_plot():
    ax = screen(128, seed=0, metrics_fn=toy_metrics).plot()
    assert ax.get_xlabel() == "grasp_force_min (N)"


def _random_designs(n=6, seed=4):
    return DESIGN_SPACE.sample(n, seed=seed, method="random")


def test_smooth_objective_gradient_matches_finite_differences():
    import casadi as ca

    Js = smooth_objective()
    x = ca.SX.sym("x", 8)
    grad = ca.Function("g", [x], [ca.gradient(Js(x), x)])
    for x0 in [PAPER.to_vector(), *_random_designs(3, seed=9)]:
        g = np.asarray(grad(x0)).ravel()
        fd = np.zeros(8)
        for j in range(8):
            h = 1e-6 * abs(x0[j])
            e = np.zeros(8)
            e[j] = h
            fd[j] = (float(Js(x0 + e)) - float(Js(x0 - e))) / (2 * h)
        # central differences: truncation ~h^2, rounding ~1e-16 / h relative
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6 * np.abs(g).max())


def test_refine_improves_the_smooth_objective_within_the_constraints():
    r = screen(128, seed=2, metrics_fn=toy_metrics)
    ref = refine(r, k=2, metrics_fn=toy_metrics)
    assert ref.X.shape == (2, 8)
    assert all(s == "Solve_Succeeded" for s in ref.status)
    assert np.all(ref.J_smooth >= ref.J_smooth_start - 1e-9)
    F = casadi_statics()
    rules = FeasibilityRules()
    for x in ref.X:
        o = F(x=x)
        assert np.asarray(o["grasp_forces"]).min() >= rules.min_grasp_force - 1e-6
        assert float(o["aperture_rest"]) >= 0.160 - 1e-8
        assert float(o["T_switch_c"]) <= 100.0
        assert x[3] <= x[4] - 1e-3 + 1e-12
        assert np.all(x >= DESIGN_SPACE.lower - 1e-12) and np.all(x <= DESIGN_SPACE.upper + 1e-12)
    assert len(ref.designs()) == 2 and len(ref.to_dataframe()) == 2


@pytest.mark.parametrize(
    "changes, expected, why",
    [
        ({}, [], "the paper's optimum: 46 N flat grasp, 223 mm aperture, switches at 24 and 86 N"),
        (
            {"k_s": 5000.0},
            ["switch_range"],
            "T_switch_c = T_pt + k_s x_max = 24 + 5 N/mm * 20 mm = 124 N > T_max",
        ),
        (
            {"T_pt": 50.0, "k_s": 20.0},
            ["crawler_band"],
            "the slider ends at 50.4 N, before the belt can beat the friction on the other finger",
        ),
    ],
)
def test_rules_on_hand_made_designs_with_the_statics(changes, expected, why):
    assert FeasibilityRules().check(PAPER.replace(**changes)) == expected, why


def test_rules_on_hand_made_designs_with_the_statics_subsets():
    rules = FeasibilityRules()
    # l_M + 2 l_P cos 30 deg - t = 40 + 103.9 - 16 = 127.9 mm < 150 + 10 mm
    small = rules.check(PAPER.replace(l_P=0.060, l_M=0.040))
    assert "aperture" in small and "switch_range" not in small
    # a large distal moment arm (R_I - r_I = 8 mm) with a weak MP arm ejects enveloped objects
    assert "no_ejection" in rules.check(PAPER.replace(R_I=0.012, r_I=0.004, R_M=0.010))


def test_screen_with_the_statics_ranks_the_paper_design_feasible():
    r = screen(256, seed=0)
    assert 0 < r.feasible.sum() < 256
    m = r.to_dataframe()
    best = r.top(1)[0]
    assert FeasibilityRules().check(best) == []
    assert m.loc[r.order[0], "objective"] == pytest.approx(np.nanmax(m["objective"]))


@pytest.fixture(scope="module")
def small_result():
    return screen(16, seed=2, metrics_fn=toy_metrics)


def test_save_leaves_no_temp_and_a_matching_pair(small_result, tmp_path):
    p = small_result.save(tmp_path / "s.csv")
    assert sorted(q.name for q in tmp_path.iterdir()) == ["s.csv", "s.csv.meta.json"]
    back = ScreeningResult.load(p)
    np.testing.assert_allclose(back.objective, small_result.objective)


def test_failed_save_keeps_the_old_pair(small_result, tmp_path, monkeypatch):
    import pandas as pd

    p = small_result.save(tmp_path / "s.csv")
    table, meta = p.read_bytes(), (tmp_path / "s.csv.meta.json").read_bytes()

    def broken(self, path, *a, **k):
        with open(path, "w") as f:
            f.write("l_D,l_P\n0.05,")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_csv", broken)
    other = screen(8, seed=5, metrics_fn=toy_metrics)
    with pytest.raises(OSError, match="No space"):
        other.save(p)
    assert p.read_bytes() == table and (tmp_path / "s.csv.meta.json").read_bytes() == meta
    assert sorted(q.name for q in tmp_path.iterdir()) == ["s.csv", "s.csv.meta.json"]


def test_stale_pair_is_recognized(small_result, tmp_path):
    """A table from one save next to the metadata of another (a save interrupted between renames)."""
    a = small_result.save(tmp_path / "a.csv")
    b = screen(8, seed=5, metrics_fn=toy_metrics).save(tmp_path / "b.csv")
    (tmp_path / "a.csv.meta.json").write_text((tmp_path / "b.csv.meta.json").read_text())
    with pytest.raises(CrawlergripError, match="does not match its metadata"):
        ScreeningResult.load(a)
    assert ScreeningResult.load(b).n == 8


def test_load_errors_are_clear(small_result, tmp_path):
    import json

    p = small_result.save(tmp_path / "s.csv")
    meta = tmp_path / "s.csv.meta.json"
    text = meta.read_text()
    meta.unlink()
    with pytest.raises(CrawlergripError, match="no metadata file s.csv.meta.json"):
        ScreeningResult.load(p)
    d = json.loads(text)
    del d["rules"], d["table_sha256"]
    meta.write_text(json.dumps(d))
    with pytest.raises(CrawlergripError, match="lacks the key.* rules"):
        ScreeningResult.load(p)
    meta.write_text("{not json")
    with pytest.raises(CrawlergripError, match="not valid JSON"):
        ScreeningResult.load(p)
    # a table without the design columns, with metadata of the old format (no checksum)
    d = json.loads(text)
    del d["table_sha256"]
    meta.write_text(json.dumps(d))
    p.write_text("a,b\n1,2\n")
    with pytest.raises(CrawlergripError, match="lacks the column.*l_D"):
        ScreeningResult.load(p)
    with pytest.raises(CrawlergripError, match="does not exist"):
        ScreeningResult.load(tmp_path / "nope.csv")


def test_metadata_without_checksum_still_loads(small_result, tmp_path):
    """Files saved before the checksum was recorded load as before."""
    import json

    p = small_result.save(tmp_path / "s.csv")
    meta = tmp_path / "s.csv.meta.json"
    d = json.loads(meta.read_text())
    del d["table_sha256"], d["table_file"]
    meta.write_text(json.dumps(d))
    assert ScreeningResult.load(p).n == small_result.n


def test_saved_table_is_in_mm_with_units_in_the_headers_and_reads_back(tmp_path):
    import pandas as pd

    from tendon_model.statics import design_metrics

    r = screen(16, seed=4, metrics_fn=design_metrics)
    p = r.save(tmp_path / "s.csv")
    df = pd.read_csv(p)
    for bare in ("l_D", "k_s", "T_pt", "aperture_rest", "grasp_force_min"):
        assert bare not in df.columns
    np.testing.assert_allclose(df["l_D_mm"], 1e3 * r.X[:, 0])
    np.testing.assert_allclose(df["k_s_N_per_mm"], 1e-3 * r.X[:, 6])
    assert "T_pt_N" in df.columns and "aperture_rest_mm" in df.columns and "grasp_force_min_N" in df.columns
    back = ScreeningResult.load(p)
    np.testing.assert_allclose(back.X, r.X)
    np.testing.assert_allclose(back.metrics["aperture_rest"], r.metrics["aperture_rest"])
    np.testing.assert_array_equal(back.order, r.order)


def test_old_si_table_with_bare_headers_still_loads(tmp_path):
    r = screen(16, seed=5, metrics_fn=toy_metrics)
    p = tmp_path / "old.csv"
    r.to_dataframe().to_csv(p, index=False)  # the 0.2 layout: SI values, bare names
    (tmp_path / "old.csv.meta.json").write_text(json.dumps(r.metadata(), default=str))
    back = ScreeningResult.load(p)
    np.testing.assert_allclose(back.X, r.X)
