"""Design parameters: validation, the design space, batches and file round trips."""

from __future__ import annotations

import copy
import json
import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tendon_model.design import (
    DESIGN_SPACE,
    OPTIMIZED,
    DesignBatch,
    GripperDesign,
    load_design,
    named_design,
    save_design,
)
from tendon_model.errors import ArgumentError, CrawlergripError, DesignError, UnknownKeyError

PAPER = GripperDesign.paper_optimum()
# Ko 2020, Table I optimum, in mm / N/mm / N as printed in the paper
TABLE_I_MM = dict(l_D=74, l_P=92, l_M=80, r_I=7, R_I=8, R_M=20, k_s=3.1, T_pt=24)


def test_paper_optimum_values_and_units():
    assert PAPER.to_mm() | TABLE_I_MM == PAPER.to_mm()  # every Table I entry, mm convention
    assert PAPER.k_s == pytest.approx(3100.0) and PAPER.l_D == pytest.approx(0.074)
    assert PAPER.r_M == pytest.approx(0.019)
    assert PAPER.in_design_space()
    assert PAPER.theta_ofs == pytest.approx(2 * math.pi / 3) and PAPER.theta_e_ofs == pytest.approx(
        math.pi / 6
    )
    assert GripperDesign.from_mm(**TABLE_I_MM) == PAPER


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("l_D", -0.01, "l_D > 0"),
        ("l_P", 2.0, r"l_P <= 1 m"),
        ("r_I", 0.0075, r"r_I <= R_I - delta"),
        ("R_M", 0.0008, r"R_M > delta"),
        ("T_pt", -1.0, "T_pt >= 0"),
        ("theta_ofs", 4.0, "0 < theta_ofs < pi"),
        ("tip_radius", 0.05, r"tip_radius <= l_D / 2"),
        ("k_s", float("nan"), "must be finite"),
        ("K", float("inf"), "must be finite"),
        ("x_max", "abc", "must be a real number"),
        ("literal_stopper", 1, "must be a bool"),
        ("l_D", True, "must be a real number"),
    ],
)
def test_bad_field_raises_naming_field_and_bound(field, value, match):
    with pytest.raises(DesignError, match=match) as e:
        PAPER.replace(**{field: value})
    assert e.value.field == field
    assert str(e.value).startswith(f"{field}=")


def test_r_I_bound_message_gives_the_number():
    with pytest.raises(DesignError, match=r"= 0\.007 m"):
        PAPER.replace(r_I=0.0071)


def test_unknown_and_missing_keys():
    with pytest.raises(UnknownKeyError, match="unknown design field 'l_X'; valid: l_D, l_P"):
        GripperDesign.from_dict({**PAPER.to_dict(), "l_X": 1.0})
    d = PAPER.to_dict()
    del d["R_I"]
    with pytest.raises(DesignError, match="R_I is required"):
        GripperDesign.from_dict(d)
    with pytest.raises(DesignError, match="must have 8 entries"):
        GripperDesign.from_vector([1, 2, 3])


def test_outside_design_space_is_allowed_but_reported():
    d = PAPER.replace(l_D=0.090)
    assert not d.in_design_space()
    v = DESIGN_SPACE.violations(d)
    assert len(v) == 1 and v[0].startswith("l_D=90 mm outside [40, 80] mm")
    # the dependent r_I bound of the space
    d2 = PAPER.replace(R_I=0.012, r_I=0.0105)
    assert d2.in_design_space()
    d3 = PAPER.replace(R_I=0.009, r_I=0.0035)
    assert DESIGN_SPACE.violations(d3) == ["r_I=3.5 mm outside [4, 8] mm"]


# ---- design space ---------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=8, max_size=8))
def test_unit_cube_points_are_always_valid_designs(u):
    X = DESIGN_SPACE.from_unit(np.array([u]))
    d = GripperDesign.from_vector(X[0])
    assert d.in_design_space()
    assert d.r_I <= d.R_I - d.delta + 1e-12
    np.testing.assert_allclose(DESIGN_SPACE.to_unit(X)[0], u, atol=1e-9)


def test_design_space_bad_inputs():
    with pytest.raises(ArgumentError, match=r"must have shape \(N, 8\)"):
        DESIGN_SPACE.from_unit(np.zeros((3, 7)))
    with pytest.raises(ArgumentError, match=r"in \[0, 1\]"):
        DESIGN_SPACE.from_unit(np.full((1, 8), 1.5))
    with pytest.raises(ArgumentError, match=r"in \[0, 1\]"):
        DESIGN_SPACE.from_unit(np.full((1, 8), np.nan))
    with pytest.raises(UnknownKeyError, match="unknown sampling method 'grid'"):
        DESIGN_SPACE.sample(4, method="grid")


@pytest.mark.parametrize("method", ["sobol", "lhs", "random"])
def test_sampling_is_seeded_and_feasible(method):
    a = DESIGN_SPACE.sample(16, seed=5, method=method)
    b = DESIGN_SPACE.sample(16, seed=5, method=method)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (16, 8)
    assert np.all(a >= DESIGN_SPACE.lower) and np.all(a <= DESIGN_SPACE.upper)
    assert np.all(a[:, 3] <= a[:, 4] - DESIGN_SPACE.delta + 1e-15)
    DesignBatch.from_vectors(a)  # validates every row


# ---- batches --------------------------------------------------------------------------


def test_batch_round_trip_and_column():
    X = DESIGN_SPACE.sample(8, seed=1)
    B = DesignBatch.from_vectors(X, x_max=0.015)
    assert len(B) == 8
    np.testing.assert_array_equal(B.to_vectors(), X)
    assert B[3] == GripperDesign.from_vector(X[3], x_max=0.015)
    assert B.column("l_D", 2).shape == (8, 1, 1)
    np.testing.assert_allclose(B.column("r_M", 0), X[:, 5] - 1e-3)
    assert DesignBatch.from_designs(list(B)).to_vectors().tolist() == X.tolist()


def test_batch_bad_inputs_name_the_index():
    X = DESIGN_SPACE.sample(4, seed=2)
    X[2, 3] = X[2, 4]  # r_I = R_I > R_I - delta
    with pytest.raises(DesignError, match=r"^r_I\[2\]="):
        DesignBatch.from_vectors(X)
    X = DESIGN_SPACE.sample(4, seed=2)
    X[1, 0] = np.nan
    with pytest.raises(DesignError, match=r"^l_D\[1\]=nan violates must be finite"):
        DesignBatch.from_vectors(X)
    with pytest.raises(ArgumentError, match=r"must have shape \(N, 8\)"):
        DesignBatch.from_vectors(np.zeros((2, 5)))
    with pytest.raises(UnknownKeyError, match="unknown design field 'foo'"):
        DesignBatch(**{k: [getattr(PAPER, k)] for k in OPTIMIZED}, foo=[1.0])
    with pytest.raises(DesignError, match="must be the same for every design"):
        DesignBatch.from_designs([PAPER, PAPER.replace(literal_stopper=True)])
    with pytest.raises(DesignError, match="must have length N = 1"):
        DesignBatch(**{k: [getattr(PAPER, k)] for k in OPTIMIZED[:-1]}, T_pt=[1.0, 2.0])
    with pytest.raises(IndexError, match="out of range for a batch of 1"):
        DesignBatch.from_designs([PAPER])[5]


def test_batch_pickles_and_copies():
    # batches travel to executor workers by pickle
    B = DesignBatch.from_vectors(DESIGN_SPACE.sample(4, seed=3), x_max=0.012)
    for B2 in (pickle.loads(pickle.dumps(B)), copy.deepcopy(B)):
        np.testing.assert_array_equal(B2.to_vectors(), B.to_vectors())
        assert B2[1] == B[1]
        assert not B2.l_D.flags.writeable
    with pytest.raises(AttributeError):
        B._missing  # noqa: B018


# ---- files ----------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_file_round_trip(tmp_path, suffix):
    d = PAPER.replace(x_max=0.0155, literal_mp_spring=True, K_damp=0.03)
    p = tmp_path / f"d{suffix}"
    save_design(d, p)
    assert load_design(p) == d
    assert named_design(p) == d
    assert GripperDesign.load(p) == d


def test_flat_and_si_files(tmp_path):
    p = tmp_path / "flat.toml"
    p.write_text("\n".join(f"{k} = {v}" for k, v in TABLE_I_MM.items()))
    assert load_design(p) == PAPER
    p = tmp_path / "si.json"
    p.write_text(json.dumps({"units": "SI", "design": {k: getattr(PAPER, k) for k in OPTIMIZED}}))
    assert load_design(p) == PAPER


@pytest.mark.parametrize(
    "name, text, err, match",
    [
        ("bad.toml", "l_D = = 3", DesignError, "must be valid TOML"),
        ("bad.json", "{l_D: 3", DesignError, "must be valid JSON"),
        ("list.json", "[1, 2]", DesignError, "must hold a table"),
        ("unit.toml", 'units = "inch"\nl_D = 74', UnknownKeyError, "unknown units 'inch'"),
        ("key.toml", "l_D = 74\nfoo = 1", UnknownKeyError, "unknown design field 'foo'"),
        ("top.toml", 'units = "mm"\nextra = 1\n[design]\nl_D = 74', UnknownKeyError, "unknown top-level key"),
        ("miss.toml", "l_D = 74", DesignError, "is required"),
        (
            "big.toml",
            "\n".join(f"{k} = {v}" for k, v in {**TABLE_I_MM, "r_I": 9}.items()),
            DesignError,
            r"r_I <= R_I - delta",
        ),
        ("d.yaml", "l_D: 74", UnknownKeyError, "unknown design file suffix '.yaml'"),
    ],
)
def test_bad_files_raise(tmp_path, name, text, err, match):
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(err, match=match):
        load_design(p)


def test_missing_file_and_unknown_name():
    with pytest.raises(FileNotFoundError, match="design file not found"):
        load_design("/nonexistent/d.toml")
    with pytest.raises(UnknownKeyError, match="unknown design 'papr'; valid: paper"):
        named_design("papr")
    assert named_design("paper") == PAPER
    assert issubclass(UnknownKeyError, CrawlergripError)
