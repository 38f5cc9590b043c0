"""Sensitivity: Sobol (Ishigami reference), Morris (linear reference), local elasticities."""

from __future__ import annotations

import numpy as np
import pytest
from analysis_fakes import toy_metrics, toy_trial

from analysis.sensitivity import (
    ISHIGAMI_SPACE,
    BoxSpace,
    MetricFunction,
    ishigami,
    ishigami_indices,
    local_sensitivity,
    morris,
    score_morris,
    sobol_indices,
)
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.errors import ArgumentError

TOY = ("grasp_force_min", "aperture_rest", "T_switch_c", "ejection_free_fraction")


def test_analytic_ishigami_indices():
    # Ishigami & Homma (1990), a = 7, b = 0.1: the values quoted throughout the literature
    ref = ishigami_indices()
    np.testing.assert_allclose(ref["S1"], [0.314, 0.442, 0.0], atol=5e-4)
    np.testing.assert_allclose(ref["ST"], [0.558, 0.442, 0.244], atol=5e-4)


def test_sobol_of_ishigami_through_the_same_path():
    r = sobol_indices(ishigami, ISHIGAMI_SPACE, n=1024, seed=0)
    ref = ishigami_indices()
    # within twice the 95 % bootstrap half-width of the estimate (about 4 standard errors)
    assert np.all(np.abs(r.S1[0] - ref["S1"]) <= 2 * r.S1_conf[0])
    assert np.all(np.abs(r.ST[0] - ref["ST"]) <= 2 * r.ST_conf[0])
    assert np.all(r.S1_conf[0] < 0.1)
    df = r.to_dataframe()
    assert list(df["parameter"]) == ["x1", "x2", "x3"]
    ax = r.plot()  # the bars are the indices (negative estimates at 0), S1 then ST
    heights = [p.get_height() for p in ax.patches]
    np.testing.assert_allclose(heights, np.r_[np.clip(r.S1[0], 0, None), np.clip(r.ST[0], 0, None)])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["x1", "x2", "x3"]


@pytest.mark.parametrize("seed", [0, 3])
def test_sobol_intervals_are_reproducible(seed):
    # SALib alone would draw the bootstrap of seed 0 from NumPy's global state
    a = sobol_indices(ishigami, ISHIGAMI_SPACE, n=64, seed=seed, num_resamples=50)
    np.random.seed(12345)
    b = sobol_indices(ishigami, ISHIGAMI_SPACE, n=64, seed=seed, num_resamples=50)
    np.testing.assert_array_equal(a.S1_conf, b.S1_conf)
    np.testing.assert_array_equal(a.ST_conf, b.ST_conf)


def test_sobol_row_wise_on_executor_matches_vectorized():
    def rowwise(x):
        return ishigami(x[None, :])[0]

    a = sobol_indices(ishigami, ISHIGAMI_SPACE, n=64, seed=2)
    b = sobol_indices(rowwise, ISHIGAMI_SPACE, n=64, seed=2, vectorized=False, workers=1, progress=False)
    np.testing.assert_array_equal(a.S1, b.S1)


def test_morris_of_linear_function_is_exact():
    # y = sum c_i x_i: every elementary effect is c_i * (range of x_i), so mu = mu* = c_i * range, sigma = 0
    space = BoxSpace(("a", "b", "c"), (0.0, -1.0, 10.0), (2.0, 1.0, 11.0))
    c = np.array([1.5, -2.0, 0.0])
    r = morris(lambda X: X @ c, space, trajectories=10, seed=1)
    rng = np.array(space.upper) - np.array(space.lower)
    np.testing.assert_allclose(r.mu[0], c * rng, atol=1e-12)
    np.testing.assert_allclose(r.mu_star[0], np.abs(c * rng), atol=1e-12)
    np.testing.assert_allclose(r.sigma[0], 0.0, atol=1e-12)
    ax = r.plot()  # one point per parameter at (mu*, sigma), labelled with its name
    xy = np.asarray(ax.lines[0].get_xydata())
    np.testing.assert_allclose(xy, np.c_[r.mu_star[0], r.sigma[0]])
    assert sorted(t.get_text() for t in ax.texts) == ["a", "b", "c"]


def test_global_metrics_respect_dependent_bound():
    seen = []

    def spy(batch):
        seen.append(np.asarray(batch.r_I) <= np.asarray(batch.R_I) - 1e-3 + 1e-15)
        return toy_metrics(batch)

    f = MetricFunction(TOY, metrics_fn=spy)
    r = sobol_indices(f, DESIGN_SPACE, n=64, seed=0)
    assert np.concatenate(seen).all()
    assert r.outputs == list(TOY) and r.S1.shape == (4, 8)
    # T_switch_c = T_pt + k_s x_max depends only on k_s and T_pt
    j = {p: i for i, p in enumerate(r.parameters)}
    k = r.outputs.index("T_switch_c")
    assert r.ST[k, j["k_s"]] + r.ST[k, j["T_pt"]] > 0.9
    assert np.all(np.abs(np.delete(r.ST[k], [j["k_s"], j["T_pt"]])) < 0.05)


def test_local_elasticities_match_closed_form():
    d = GripperDesign.paper_optimum()  # r_I = R_I - delta: one-sided differences at the bound
    loc = local_sensitivity(d, TOY, method="fd", metrics_fn=toy_metrics)
    E = loc.to_dataframe()
    # grasp_force_min = T_max R_M / l_P: elasticities +1 (R_M), -1 (l_P), 0 elsewhere
    assert E.loc["grasp_force_min", "R_M"] == pytest.approx(1.0, abs=1e-6)
    assert E.loc["grasp_force_min", "l_P"] == pytest.approx(-1.0, abs=1e-6)
    assert E.loc["grasp_force_min", "l_D"] == pytest.approx(0.0, abs=1e-9)
    # T_switch_c = T_pt + k_s x_max: elasticity of k_s is k_s x_max / T_switch_c
    tc = d.T_pt + d.k_s * d.x_max
    assert E.loc["T_switch_c", "k_s"] == pytest.approx(d.k_s * d.x_max / tc, rel=1e-6)
    # ejection = 1 - 2 (R_I - r_I)/R_I, evaluated exactly at the r_I bound (one-sided there)
    e = 1 - 2 * (d.R_I - d.r_I) / d.R_I
    assert E.loc["ejection_free_fraction", "r_I"] == pytest.approx(2 * d.r_I / d.R_I / e, rel=1e-5)
    assert set(loc.method) == {"fd"}
    ax = loc.plot()  # the heat map shows the elasticities, clipped to its colour range
    shown = np.ma.filled(ax.images[0].get_array().astype(float), np.nan)
    lim = ax.images[0].norm.vmax
    E_all = np.asarray(loc.elasticity, dtype=float)
    np.testing.assert_allclose(shown, np.clip(E_all, -lim, lim), equal_nan=True)


def test_score_morris_batch_evaluated():
    r = score_morris(
        trajectories=2,
        seed=0,
        objects=["box:50x10", "cyl:20"],
        trials=1,
        workers=1,
        progress=False,
        trial_fn=toy_trial,
    )
    assert r.outputs[0] == "score" and r.mu_star.shape[1] == 8
    # the toy's height depends on l_D only: every other parameter has zero effect on the score
    assert r.mu_star[0, 0] > 0 and np.allclose(r.mu_star[0, 1:], 0.0, atol=1e-12)


@pytest.mark.parametrize("kw, field", [({"n": -3}, "samples"), ({"seed": -1}, "seed")])
def test_bad_sobol_input(kw, field):
    with pytest.raises(ArgumentError, match=field):
        sobol_indices(ishigami, ISHIGAMI_SPACE, **{"n": 8, **kw})


@pytest.mark.parametrize(
    "kw, field",
    [({"trajectories": 1}, "trajectories"), ({"num_levels": 3}, "num_levels"), ({"seed": 1.0}, "seed")],
)
def test_bad_morris_input(kw, field):
    with pytest.raises(ArgumentError, match=field):
        morris(ishigami, ISHIGAMI_SPACE, **{"trajectories": 4, **kw})


def test_bad_box_and_step():
    with pytest.raises(ArgumentError, match="x"):
        BoxSpace(("x",), (1.0,), (0.0,))
    with pytest.raises(ArgumentError, match="rel_step"):
        local_sensitivity(GripperDesign.paper_optimum(), TOY, rel_step=0.5, metrics_fn=toy_metrics)


def test_unknown_metric():
    with pytest.raises(ValueError, match="unknown metric 'nope'"):
        MetricFunction(("nope",))


def test_symbolic_elasticities_agree_with_finite_differences():
    d = GripperDesign.paper_optimum(k_s=2000.0)
    names = ("T_switch_b", "T_switch_c", "grasp_force_min")
    auto = local_sensitivity(d, names, method="auto", metrics_fn=toy_metrics)
    fd = local_sensitivity(d, names, method="fd", metrics_fn=toy_metrics)
    # the toy's switch tensions are the physical closed forms, so the CasADi form applies to them;
    # its grasp force is not the parallel-grasp balance, so that metric stays with differences
    assert auto.method == ["symbolic", "symbolic", "fd"]
    np.testing.assert_allclose(auto.elasticity, fd.elasticity, rtol=1e-6, atol=1e-9)
    with pytest.raises(ValueError, match="symbolic gradient"):
        local_sensitivity(d, names, method="symbolic", metrics_fn=toy_metrics)


def test_statics_symbolic_elasticities_match_finite_differences_at_the_paper_design():
    d = GripperDesign.paper_optimum()
    names = ("grasp_force_min", "grasp_force_max", "grasp_force_flatness", "aperture_rest", "T_switch_c")
    auto = local_sensitivity(d, names, method="symbolic")
    fd = local_sensitivity(d, names, method="fd")
    assert auto.method == ["symbolic"] * 5
    # central differences with a 1e-5 relative step: truncation error ~1e-10, rounding ~1e-10
    np.testing.assert_allclose(auto.elasticity, fd.elasticity, rtol=1e-6, atol=1e-7)
    E = auto.to_dataframe()
    # closed forms: aperture = l_M + 2 l_P cos 30 deg - t, so its l_M elasticity is l_M / aperture
    assert E.loc["aperture_rest", "l_M"] == pytest.approx(d.l_M / auto.values[3], rel=1e-9)
    assert E.loc["T_switch_c", "k_s"] == pytest.approx(d.k_s * d.x_max / (d.T_pt + d.k_s * d.x_max), rel=1e-9)


def test_sobol_of_statics_metrics_runs_and_marks_non_finite_outputs():
    f = MetricFunction(("T_switch_c", "ip_flexion_onset_tension"))
    r = sobol_indices(f, DESIGN_SPACE, n=64, seed=0)
    j = {p: i for i, p in enumerate(r.parameters)}
    # T_switch_c = T_pt + k_s x_max: only k_s and T_pt matter
    assert r.ST[0, j["k_s"]] + r.ST[0, j["T_pt"]] > 0.9
    assert r.n_nonfinite[1] > 0 and np.isnan(r.S1[1]).all()


@pytest.mark.slow
def test_score_morris_with_the_simulator_on_two_workers(tmp_path):
    out = tmp_path / "morris.csv"
    kw = dict(trajectories=2, seed=1, objects=["box:50x30"], trials=1, workers=2, out=out, progress=False)
    r = score_morris(**kw)
    assert r.outputs[:4] == ["score", "mean", "minimum", "n_invalid"]
    assert np.isfinite(r.mu_star[0]).all() and len(out.read_text().splitlines()) == 1 + 2 * 9
    again = score_morris(**kw)  # every design is read back from the table: identical indices
    np.testing.assert_array_equal(again.mu_star, r.mu_star)
