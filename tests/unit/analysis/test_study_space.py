"""Search spaces as data (issue 25): space files, base designs, derived bounds, resume checks."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import optuna
import pytest

from analysis.study import (
    DEFAULT_SPACE_FILE,
    EXTENDED_SPACE_FILE,
    STUDY_PARAMS,
    AnalyticObjective,
    SearchSpace,
    StudyError,
    StudyRecord,
    default_space,
    load_space,
    open_study,
    optimize,
)
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.errors import ArgumentError, DesignError, UnknownKeyError

optuna.logging.set_verbosity(optuna.logging.WARNING)

#: A designer's space: five Table I parameters, k_s on a log scale, the stroke and the tip
#: searched, T_max fixed (their motor), the rest from the base design.
SPACE_TOML = """
units = "mm"
[search]
l_D = { low = 50.0, high = 80.0 }
R_I = { low = 8.0, high = 12.0 }
r_I = { low = 4.0, high = 11.0 }
k_s = { low = 0.05, high = 5.0, scale = "log" }
T_pt = { low = 1.0, high = 40.0 }
x_max = { low = 5.0, high = 30.0 }
tip_radius = { low = 4.0, high = 30.0 }
[fixed]
T_max = 80.0
"""


@pytest.fixture
def space_file(tmp_path):
    p = tmp_path / "space.toml"
    p.write_text(SPACE_TOML)
    return p


def test_default_space_file_is_table_i():
    """The shipped default file holds DESIGN_SPACE's bounds and gives the suggestion order of old studies."""
    f, d = load_space(DEFAULT_SPACE_FILE), default_space()
    assert f.difference(d.to_dict()) == []
    assert d.optuna_names() == STUDY_PARAMS
    for p in d.params:
        i = DESIGN_SPACE.names.index(p.name)
        assert (p.low, p.high, p.scale) == (DESIGN_SPACE.lower[i], DESIGN_SPACE.upper[i], "linear")
    ext = load_space(EXTENDED_SPACE_FILE)
    assert set(ext.searched) == {*DESIGN_SPACE.names, "x_max", "tip_radius"}
    assert ext.param("k_s").scale == "log"


def test_space_file_with_fixed_and_log_field(space_file, tmp_path):
    """A study over a space file: the fixed field is fixed, k_s is log-sampled, the derived bounds hold."""
    storage = f"journal:{tmp_path}/s.log"
    s = optimize(
        "designer",
        storage,
        n_trials=40,
        objective=AnalyticObjective(),
        space=space_file,
        prune_infeasible=False,
        seed=1,
        sampler="random",
    )
    study = s.study
    cfg = study.user_attrs["crawlergrip_config"]
    assert cfg["search_space"] == load_space(space_file).to_dict()
    assert cfg["search_space"]["fixed"] == {"T_max": 80.0}
    done = [t for t in study.get_trials() if t.state == optuna.trial.TrialState.COMPLETE]
    assert len(done) >= 30
    dist = done[0].distributions
    assert dist["k_s"].log and not dist["l_D"].log
    assert "r_I_frac" in dist and "tip_radius_frac" in dist and "x_max" in dist
    rec = StudyRecord.from_study(study, importance="none", n_boot=10)
    ks = []
    for t in done:
        d = rec.design_of(t.number)
        assert d.T_max == 80.0  # fixed by the space
        assert d.l_P == GripperDesign.paper_optimum().l_P  # from the base design
        assert d.r_I <= d.R_I - d.delta + 1e-12
        assert d.tip_radius <= d.l_D / 2 + 1e-12
        assert 0.005 - 1e-12 <= d.x_max <= 0.030 + 1e-12
        ks.append(d.k_s)
        assert d.k_s == pytest.approx(t.params["k_s"], rel=1e-12)
    # log scale: random draws below the geometric midpoint 500 N/m of [50, 5000] N/m are ~50 %
    # (binomial sd 8 % for 40 draws); a linear draw would put 9 % there
    assert 0.25 < np.mean(np.array(ks) < 500.0) < 0.75
    # the record's table, effects and best design use the study's own space
    df = rec.to_dataframe()
    assert {"x_max_mm", "tip_radius_mm"} <= set(df.columns)
    assert {e["feature"] for e in rec.effects} >= {"x_max", "tip_radius", "k_s"}
    assert "l_P" not in {e["feature"] for e in rec.effects}  # not searched
    assert set(rec.best_params_mm()) >= {"x_max", "tip_radius"}
    assert rec.best_design().T_max == 80.0


def test_resume_with_another_space_or_base_is_refused(space_file, tmp_path):
    storage = f"journal:{tmp_path}/r.log"
    kw = dict(objective=AnalyticObjective(), prune_infeasible=False)
    optimize("r", storage, n_trials=3, space=space_file, **kw)
    other = tmp_path / "other.toml"
    other.write_text(
        SPACE_TOML.replace("x_max = { low = 5.0, high = 30.0 }", "x_max = { low = 5.0, high = 25.0 }")
    )
    with pytest.raises(
        StudyError, match=r"another search space: x_max \[5, 30\] mm in the study, \[5, 25\] mm in this run"
    ):
        optimize("r", storage, n_trials=4, space=other, **kw)
    with pytest.raises(
        StudyError, match="another search space: .*x_max search in the study, not in this run"
    ):
        optimize("r", storage, n_trials=4, space=DEFAULT_SPACE_FILE, **kw)
    base = tmp_path / "motor.toml"
    GripperDesign.paper_optimum(link_thickness=0.012).save(base)
    with pytest.raises(
        StudyError, match=r"another base design: link_thickness 16.0 in the study, 12.0 in this run"
    ):
        optimize("r", storage, n_trials=4, base_design=base, **kw)
    # without a space or base the study's own are used, and the study resumes
    s = optimize("r", storage, n_trials=5, **kw)
    assert s.n_complete == 5
    assert all("x_max" in t.params for t in s.study.get_trials())


def test_base_design_gives_the_fixed_fields_and_is_recorded(tmp_path):
    base = GripperDesign.paper_optimum(T_max=60.0, x_max=0.012, tip_radius=0.006)
    s = optimize(
        "b", ":memory:", n_trials=4, objective=AnalyticObjective(), base_design=base, prune_infeasible=False
    )
    cfg = s.study.user_attrs["crawlergrip_config"]
    assert cfg["base_design_mm"]["T_max"] == 60.0 and cfg["base_design_mm"]["x_max"] == pytest.approx(12.0)
    rec = StudyRecord.from_study(s.study, importance="none", n_boot=10)
    d = rec.best_design()
    assert (d.T_max, d.x_max, d.tip_radius) == (60.0, pytest.approx(0.012), pytest.approx(0.006))


def test_old_study_without_recorded_space_joins_as_table_i(tmp_path):
    storage = f"journal:{tmp_path}/o.log"
    optimize("o", storage, n_trials=2, objective=AnalyticObjective(), prune_infeasible=False)
    st = open_study("o", storage)
    cfg = dict(st.user_attrs["crawlergrip_config"])
    del cfg["search_space"], cfg["base_design_mm"]  # as written before issue 25
    st.set_user_attr("crawlergrip_config", cfg)
    s = optimize("o", storage, n_trials=3, objective=AnalyticObjective(), prune_infeasible=False)
    assert s.n_complete == 3
    with pytest.raises(StudyError, match="another search space"):
        optimize("o", storage, n_trials=4, objective=AnalyticObjective(), space=EXTENDED_SPACE_FILE)


def test_empty_dependent_range_is_pruned_as_constraint():
    """r_I searched above R_I - delta (R_I fixed): the trial is pruned naming the derived bound."""
    space = SearchSpace.from_dict(
        {"search": {"l_D": {"low": 50, "high": 80}, "r_I": {"low": 8.5, "high": 10}}, "fixed": {"R_I": 9.0}}
    )
    s = optimize(
        "c", ":memory:", n_trials=2, objective=AnalyticObjective(), space=space, prune_infeasible=False
    )
    ts = s.study.get_trials()
    assert all(t.state == optuna.trial.TrialState.PRUNED for t in ts)
    assert ts[0].user_attrs["pruned_reason"] == "constraint"
    assert "r_I <= R_I - delta = 8 mm" in ts[0].user_attrs["constraint"]


@pytest.mark.parametrize(
    "table, exc, words",
    [
        ({"search": {"l_X": {"low": 1, "high": 2}}}, UnknownKeyError, ["l_X", "design field"]),
        ({"search": {"l_D": {"low": 80, "high": 40}}}, ArgumentError, ["l_D.low", "< l_D.high = 40"]),
        (
            {"search": {"k_s": {"low": 0, "high": 5, "scale": "log"}}},
            ArgumentError,
            ["k_s.low", "> 0", "log"],
        ),
        (
            {"search": {"k_s": {"low": 1, "high": 5, "scale": "cubic"}}},
            UnknownKeyError,
            ["cubic", "linear, log"],
        ),
        ({"search": {"l_D": {"low": 40}}}, ArgumentError, ["l_D.high", "required"]),
        ({"search": {"l_D": {"low": "a", "high": 50}}}, ArgumentError, ["l_D.low", "finite number"]),
        ({"search": {"l_D": {"low": 40, "hi": 50}}}, UnknownKeyError, ["hi", "low, high"]),
        ({"fixed": {"T_max": 50}}, ArgumentError, ["at least one field"]),
        ({"search": {"literal_stopper": {"low": 0, "high": 1}}}, ArgumentError, ["literal_stopper", "flag"]),
    ],
)
def test_bad_space_names_field_and_bound(table, exc, words):
    with pytest.raises(exc) as e:
        SearchSpace.from_dict(table)
    for w in words:
        assert w in str(e.value)


def test_bound_breaking_a_field_rule_is_refused_before_the_storage(tmp_path):
    """x_max.low = 0 breaks x_max > 0: refused naming the bound, and no study file is written."""
    space = SearchSpace.from_dict({"search": {"x_max": {"low": 0.0, "high": 20.0}}})
    with pytest.raises(DesignError, match=r"x_max.low=0 mm violates x_max > 0"):
        optimize("x", f"journal:{tmp_path}/x.log", n_trials=1, objective=AnalyticObjective(), space=space)
    assert not (tmp_path / "x.log").exists()


def test_enqueued_paper_outside_the_space_names_the_bound():
    space = SearchSpace.from_dict({"search": {"l_D": {"low": 40, "high": 60}}})
    with pytest.raises(DesignError, match=r"l_D=74 mm violates 40 <= l_D <= 60 mm"):
        optimize("e", ":memory:", n_trials=1, objective=AnalyticObjective(), space=space, enqueue_paper=True)


def test_params_round_trip_with_log_and_dependent_fields():
    sp = load_space(EXTENDED_SPACE_FILE)
    d = GripperDesign.paper_optimum(x_max=0.017, tip_radius=0.0065, k_s=420.0, r_I=0.0055)
    back = sp.design(sp.params_of(d), GripperDesign.paper_optimum())
    for k in ("x_max", "tip_radius", "k_s", "r_I", "R_I", "l_D"):
        assert getattr(back, k) == pytest.approx(getattr(d, k), rel=1e-12)


def test_cli_space_and_resume_refusal(space_file, tmp_path):
    """`optimize --space` records the space; a resume with another is one line, exit status 2."""
    storage = f"journal:{tmp_path}/cli.log"
    base = [sys.executable, "-m", "analysis", "optimize", "--study", "cli", "--storage", storage]
    common = ["--objective", "analytic", "--workers", "1", "--no-prune", "--quiet", "--no-jit"]
    r = subprocess.run(
        [*base, "--trials", "2", "--space", str(space_file), *common, "--json"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["n_complete"] == 2
    r = subprocess.run(
        [*base, "--trials", "3", "--space", str(DEFAULT_SPACE_FILE), *common], capture_output=True, text=True
    )
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "another search space" in lines[0] and "x_max search in the study" in lines[0]
    bad = tmp_path / "bad.toml"
    bad.write_text('[search]\nk_s = { low = -1.0, high = 5.0, scale = "log" }\n')
    r = subprocess.run(
        [
            *base.copy()[:-2],
            "--storage",
            f"journal:{tmp_path}/b.log",
            "--trials",
            "1",
            "--space",
            str(bad),
            *common,
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "k_s.low" in r.stderr and "> 0" in r.stderr
    assert not (tmp_path / "b.log").exists()
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "analysis",
            "study",
            "show",
            "--study",
            "cli",
            "--storage",
            storage,
            "--no-rescore",
            "--importance",
            "none",
            "--n-boot",
            "10",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "search space: l_D [50, 80] mm" in r.stdout and "k_s [0.05, 5] log N/mm" in r.stdout
    assert "fixed: T_max = 80 N" in r.stdout


def test_space_to_toml_round_trip(tmp_path):
    sp = load_space(EXTENDED_SPACE_FILE)
    p = tmp_path / "x.toml"
    p.write_text(sp.to_toml())
    assert load_space(p).difference(sp.to_dict()) == []
    assert math.isclose(load_space(p).param("x_max").high, 0.030)
