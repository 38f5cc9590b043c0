"""The slider law's linear pieces and the implicit belt update."""

from __future__ import annotations

import numpy as np
import pytest

from planar_sim.crawler import SliderLaw, belt_update
from tendon_model.compiled import scalar_model
from tendon_model.design import GripperDesign

DESIGNS = [
    GripperDesign.paper_optimum(),
    GripperDesign.paper_optimum(k_s=200.0, T_pt=2.0, x_max=0.012, K=3e4),
]


@pytest.mark.parametrize("design", DESIGNS)
def test_pieces_reproduce_the_compiled_slider(design):
    """The one source of truth is scalar_model(design).slider (eq. 3-6)."""
    law = SliderLaw.from_design(design)
    ref = scalar_model(design).slider
    rng = np.random.default_rng(1)
    xs = np.concatenate(
        [
            rng.uniform(-0.01, 0.05, 400),
            np.array(law.breaks),
            np.array(law.breaks) + 1e-9,
            np.array(law.breaks) - 1e-9,
        ]
    )
    for x in xs:
        x_s, T_s = ref(float(x))
        assert law.tension(float(x)) == pytest.approx(T_s, rel=1e-9, abs=1e-6)
        assert law.position(float(x)) == pytest.approx(x_s, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("design", DESIGNS)
def test_belt_update_solves_the_implicit_equation(design):
    law = SliderLaw.from_design(design)
    rng = np.random.default_rng(2)
    dt, m, b = 1e-3, 0.005, 0.5
    for _ in range(500):
        x, v, w = rng.uniform(-0.005, 0.04), rng.uniform(-1, 1), rng.uniform(-0.3, 0.3)
        T_m = rng.uniform(0, 100)
        v1, T_s, piece = belt_update(law, x, v, w, T_m, m, b, dt)
        x1 = x + dt * (v1 + w)
        assert T_s == pytest.approx(law.tension(x1), abs=1e-6)
        assert (
            law.piece(x1) == piece
            or abs(x1 - law.breaks[min(piece, 2)]) < 1e-12
            or abs(x1 - law.breaks[max(piece - 1, 0)]) < 1e-12
        )
        residual = m * (v1 - v) / dt + b * v1 + T_s - T_m
        assert residual == pytest.approx(0.0, abs=1e-6 * max(1.0, T_m))


def test_unloaded_belt_settles_at_the_free_slider_position():
    """An unloaded, still hand: T_s -> T_m and x_s -> (T_m - T_pt)/k_s in mode b (SPEC: switches at
    T_pt and T_pt + k_s*x_max)."""
    d = DESIGNS[0]
    law = SliderLaw.from_design(d)
    for T_m, expect_piece in ((10.0, 1), (50.0, 2), (99.0, 3)):
        x, v = 0.0, 0.0
        for _ in range(5000):
            v, T_s, piece = belt_update(law, x, v, 0.0, T_m, 0.005, 0.5, 1e-3)
            x += 1e-3 * v
        assert T_s == pytest.approx(T_m, rel=1e-6)
        assert piece == expect_piece
        if expect_piece == 2:
            assert law.position(x) == pytest.approx((T_m - d.T_pt) / d.k_s, rel=1e-3)
