"""A resumable batch table records its settings and refuses to resume with others (no mixed result sets)."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest
from analysis_fakes import toy_trial

from analysis.batch import BatchError, evaluate_batch, read_batch_table, settings_path
from analysis.scoring import ScoreFunction
from tendon_model.design import DESIGN_SPACE


@dataclass(frozen=True)
class ToyProtocol:
    friction_belt: float = 1.0


def _fn(**kw):
    base = dict(objects=("box:50x10", "cyl:20"), trials=1, seed=0, trial_fn=toy_trial)
    return ScoreFunction(**{**base, **kw})


X = DESIGN_SPACE.sample(8, seed=3)


def test_settings_are_recorded_beside_the_table(tmp_path):
    out = tmp_path / "s.csv"
    evaluate_batch(_fn(protocol=ToyProtocol()), X, workers=1, out=out, progress=False)
    side = json.loads(settings_path(out).read_text())["settings"]
    assert side["objects"] == ["box:50x10", "cyl:20"] and side["trials"] == 1 and side["seed"] == 0
    assert len(side["protocol_digest"]) == 12


@pytest.mark.parametrize(
    "other, word",
    [
        (dict(seed=1), "seed 0 -> 1"),
        (dict(trials=2), "trials 1 -> 2"),
        (dict(objects=("cyl:20",)), "objects"),
        (dict(protocol=ToyProtocol(friction_belt=0.8)), "protocol_digest"),
    ],
)
def test_resume_with_other_settings_is_refused(tmp_path, other, word):
    out = tmp_path / "s.csv"
    Y = evaluate_batch(_fn(protocol=ToyProtocol()), X, workers=1, out=out, progress=False)
    before = out.read_bytes()
    with pytest.raises(BatchError, match=word) as e:
        evaluate_batch(_fn(**{"protocol": ToyProtocol(), **other}), X, workers=1, out=out, progress=False)
    assert str(out) in str(e.value) and "\n" not in str(e.value)
    assert out.read_bytes() == before  # nothing appended: one result set per file
    assert len(read_batch_table(out)) == len(X)
    again = evaluate_batch(_fn(protocol=ToyProtocol()), X, workers=1, out=out, progress=False)
    np.testing.assert_array_equal(again, Y)  # the same settings still resume


def test_table_without_sidecar_resumes_as_before(tmp_path):
    out = tmp_path / "old.csv"
    evaluate_batch(_fn(), X[:3], workers=1, out=out, progress=False)
    settings_path(out).unlink()  # as written by an older crawlergrip
    evaluate_batch(_fn(), X, workers=1, out=out, progress=False)
    assert len(read_batch_table(out)) == len(X)
