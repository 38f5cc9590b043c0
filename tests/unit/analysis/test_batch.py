"""Batch evaluation: the X -> Y contract, executors, the results table and resume."""

from __future__ import annotations

import concurrent.futures as cf

import numpy as np
import pytest
from analysis_fakes import CountingFn, quadratic

from analysis.batch import BatchError, evaluate_batch, read_batch_table, row_key


def _X(n=12, d=3, seed=1):
    return np.random.default_rng(seed).random((n, d))


def _expected(X):
    return np.stack([quadratic(x) for x in X])


def test_serial_matches_direct_evaluation():
    X = _X()
    Y = evaluate_batch(quadratic, X, workers=1, progress=False)
    assert Y.shape == (12, 2)
    np.testing.assert_array_equal(Y, _expected(X))


def test_process_pool_and_thread_pool_give_identical_rows():
    X = _X(20)
    Yp = evaluate_batch(quadratic, X, workers=2, progress=False)
    with cf.ThreadPoolExecutor(3) as ex:
        Yt = evaluate_batch(quadratic, X, executor=ex, progress=False)
    np.testing.assert_array_equal(Yp, _expected(X))
    np.testing.assert_array_equal(Yt, _expected(X))


def test_resume_skips_finished_rows(tmp_path):
    X = _X(10)
    out = tmp_path / "rows.csv"
    log = tmp_path / "calls.log"
    fn = CountingFn(str(log))
    Y1 = evaluate_batch(fn, X[:6], workers=1, out=out, progress=False)
    assert len(log.read_text().splitlines()) == 6
    Y2 = evaluate_batch(fn, X, workers=2, out=out, progress=False)
    assert len(log.read_text().splitlines()) == 10  # only the 4 new rows ran
    np.testing.assert_array_equal(Y2[:6], Y1)
    np.testing.assert_array_equal(Y2, _expected(X))
    evaluate_batch(fn, X, workers=1, out=out, progress=False)
    assert len(log.read_text().splitlines()) == 10
    df = read_batch_table(out)
    assert len(df) == 10 and list(df.columns[:2]) == ["key", "row"]


def test_changed_config_reevaluates(tmp_path):
    X = _X(4)
    out = tmp_path / "rows.csv"
    log = tmp_path / "calls.log"
    fn = CountingFn(str(log))
    evaluate_batch(fn, X, workers=1, out=out, progress=False)
    evaluate_batch(fn, X, workers=1, out=out, progress=False, config={"kind": "other"})
    assert len(log.read_text().splitlines()) == 8


def test_half_written_row_is_ignored_and_repaired(tmp_path):
    X = _X(5)
    out = tmp_path / "rows.csv"
    log = tmp_path / "calls.log"
    fn = CountingFn(str(log))
    evaluate_batch(fn, X[:3], workers=1, out=out, progress=False)
    text = out.read_text()
    last = text.splitlines()[-1]
    out.write_text(text[: len(text) - len(last) // 2 - 1])  # a crash in the middle of row 3
    assert len(read_batch_table(out)) == 2
    Y = evaluate_batch(fn, X, workers=1, out=out, progress=False)
    assert len(log.read_text().splitlines()) == 3 + 3
    np.testing.assert_array_equal(Y, _expected(X))
    assert len(read_batch_table(out)) == 5
    assert all(line.count(",") == text.splitlines()[0].count(",") for line in out.read_text().splitlines())


def test_failure_keeps_finished_rows(tmp_path):
    X = _X(6)
    X[4, 0] = 0.5
    out = tmp_path / "rows.csv"
    fn = CountingFn(str(tmp_path / "calls.log"), fail_on=0.5)
    with pytest.raises(BatchError, match="row 4"):
        evaluate_batch(fn, X, workers=1, out=out, progress=False)
    assert len(read_batch_table(out)) == 4
    Y = evaluate_batch(fn, X, workers=1, out=out, progress=False, on_error="nan")
    assert np.isnan(Y[4]).all() and np.isfinite(np.delete(Y, 4, axis=0)).all()


def test_keyboard_interrupt_keeps_finished_rows(tmp_path):
    X = _X(8)
    out = tmp_path / "rows.csv"
    calls = {"n": 0}

    def interrupting(x):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return quadratic(x)

    with pytest.raises(KeyboardInterrupt):
        evaluate_batch(interrupting, X, workers=1, out=out, progress=False)
    assert len(read_batch_table(out)) == 3


def test_row_key_depends_on_vector_and_config():
    x = np.array([1.0, 2.0])
    assert row_key(x, "a") == row_key(x.copy(), "a")
    assert row_key(x, "a") != row_key(x, "b")
    assert row_key(x, "a") != row_key(x + 1e-15, "a")


@pytest.mark.parametrize("bad", [0, -1, 1.5])
def test_bad_workers(bad):
    with pytest.raises(ValueError, match="workers"):
        evaluate_batch(quadratic, _X(2), workers=bad, progress=False)
