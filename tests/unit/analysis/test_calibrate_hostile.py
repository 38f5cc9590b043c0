"""Calibration refuses meaningless data with the right reason (issue 27, item 9)."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from analysis.calibrate import CalibrationError, Measurements, calibrate, read_measurements
from tendon_model.design import GripperDesign
from tendon_model.errors import CrawlergripWarning, InputFileError

PAPER = GripperDesign.paper_optimum()
EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "friction" / "fig7_illustrative.csv"
HEAD = "width [mm],T_m [N],grasp_force [N]\n"


@pytest.mark.parametrize(
    "rows, words",
    [
        ("10,100,-21\n20,100,21\n", ("row 2", "grasp_force -21 N is outside (0, 10000] N")),
        ("10,100,0\n20,100,21\n", ("row 2", "grasp_force 0 N")),
        ("1e300,100,21\n20,100,21\n", ("row 2", "width 1e+300 mm is outside (0, 1000] mm")),
        ("10,1e6,21\n20,100,21\n", ("row 2", "T_m 1e+06 N is outside (0, 10000] N")),
        ("10,-100,21\n", ("row 2", "T_m -100 N")),
    ],
)
def test_out_of_range_rows_are_refused_naming_the_row(tmp_path, rows, words):
    p = tmp_path / "m.csv"
    p.write_text(HEAD + rows)
    with pytest.raises(InputFileError) as e:
        read_measurements(p)
    for w in words:
        assert w in str(e.value)


def test_degrees_under_rad_is_refused_as_a_unit_mix_up(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("T_m [N],theta_M [rad]\n50,60\n")  # 60 degrees written under [rad]
    with pytest.raises(InputFileError, match=r"theta_M 3437.* deg is outside \(0, 180\] deg .*unit mix-up"):
        read_measurements(p)


def test_a_width_in_mm_under_m_is_refused_as_a_unit_mix_up(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("width [m],T_m [N],grasp_force [N]\n40,100,21\n")
    with pytest.raises(InputFileError, match=r"width 40000 mm is outside .*unit mix-up"):
        read_measurements(p)


def test_a_duplicated_column_is_refused(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("width [mm],T_m [N],grasp_force [N],width [mm]\n10,100,21,20\n")
    with pytest.raises(InputFileError, match=r"column 'width' appears twice \(columns 1, 4\)"):
        read_measurements(p)


def test_a_byte_order_mark_is_read(tmp_path):
    p = tmp_path / "m.csv"
    p.write_bytes(b"\xef\xbb\xbf" + EXAMPLE.read_bytes())
    a, b = read_measurements(p), read_measurements(EXAMPLE)
    assert np.array_equal(a.value, b.value) and np.array_equal(a.width, b.width)


def _api(values, widths=None):
    n = len(values)
    w = np.full(n, 0.04) if widths is None else np.asarray(widths, dtype=float)
    return Measurements(
        np.array(["grasp_force"] * n),
        np.asarray(values, dtype=float),
        w,
        np.full(n, 100.0),
        np.array(["closing"] * n),
    )


@pytest.mark.parametrize(
    "meas, match",
    [
        (_api([21.0, math.nan, 21.0]), r"measurement 1 \(grasp_force\): value nan must be finite"),
        (
            _api([21.0, 21.0, 21.0], [0.04, math.nan, 0.04]),
            r"measurement 1 \(grasp_force\): width must be finite",
        ),
        (_api([21.0, -3.0, 21.0]), "measurement 1: grasp_force -3 N is outside"),
    ],
)
def test_api_measurements_with_nan_or_out_of_range_values_are_refused(meas, match):
    with pytest.raises(CalibrationError, match=match):
        calibrate(PAPER, meas, "mu_t")


def test_a_fit_stuck_on_its_bound_is_flagged():
    # The slider switching at 200 N asks for more slider friction than F_sl <= 50 N allows.
    n = 4
    meas = Measurements(
        np.array(["T_switch_b"] * n),
        200.0 * np.linspace(1, 1.05, n),
        np.full(n, np.nan),
        np.full(n, np.nan),
        np.array(["closing"] * n),
    )
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        res = calibrate(PAPER, meas, "F_sl")
    assert res.values[0] == pytest.approx(50.0, abs=1e-4)
    msgs = [str(x.message) for x in w if issubclass(x.category, CrawlergripWarning)]
    assert len(msgs) == 1 and "F_sl = 50 is at the upper bound of its fit range [0, 50]" in msgs[0]


def test_a_good_fit_gives_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", CrawlergripWarning)
        res = calibrate(PAPER, EXAMPLE, "mu_t")
    assert 0.05 < res.values[0] < 0.2
