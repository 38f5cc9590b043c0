"""DESIGN_SPACE.around: seeded, feasible neighbourhoods of a design."""

from __future__ import annotations

import numpy as np
import pytest

from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.errors import ArgumentError


def test_around_starts_at_the_design_and_stays_feasible_and_near():
    d = GripperDesign.paper_optimum()
    X = DESIGN_SPACE.around(d, 50, spread=0.05, seed=3)
    assert X.shape == (50, 8)
    np.testing.assert_allclose(X[0], d.to_vector(), rtol=1e-12)
    for x in X:
        GripperDesign.from_vector(x)  # every row is a valid design
        assert DESIGN_SPACE.contains(GripperDesign.from_vector(x))
    U = DESIGN_SPACE.to_unit(X)
    step = np.abs(U[1:] - U[0])
    # normal steps of 0.05 of the range (clipped at the box): none beyond 5 standard deviations
    assert step.max() <= 0.25 and step.mean() > 0.01


def test_around_is_seeded():
    d = GripperDesign.paper_optimum()
    a = DESIGN_SPACE.around(d, 5, seed=1)
    np.testing.assert_array_equal(a, DESIGN_SPACE.around(d, 5, seed=1))
    assert not np.array_equal(a, DESIGN_SPACE.around(d, 5, seed=2))


@pytest.mark.parametrize("kw", [{"n": 0}, {"n": 2.5}, {"spread": -0.1}, {"spread": float("nan")}])
def test_around_rejects_bad_arguments(kw):
    args = {"n": 3, "spread": 0.05, **kw}
    with pytest.raises(ArgumentError):
        DESIGN_SPACE.around(GripperDesign.paper_optimum(), args["n"], args["spread"])
