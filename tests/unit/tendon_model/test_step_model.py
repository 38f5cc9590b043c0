"""tendon_model.scalar.step_model: the step functions with their design terms as an argument, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from tendon_model import scalar
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.scalar import STEP_TEMPLATES, scalar_model, step_model

PAPER = GripperDesign.paper_optimum()
DESIGNS = [
    PAPER,
    PAPER.replace(mu_t=0.1, F_sl=0.5, tau_f=0.002),
    PAPER.replace(literal_mp_spring=True),
    *(GripperDesign.from_vector(x) for x in DESIGN_SPACE.sample(12, seed=7, method="lhs")),
]


def _states(rng, n=40):
    for _ in range(n):
        q = [float(v) for v in rng.uniform(-0.5, 2.5, 4)]
        dq = [float(v) for v in rng.normal(size=4)]
        T = [float(v) for v in rng.uniform(0, 100, 2)]
        yield q, dq, T, float(rng.normal()) * 0.05


@pytest.mark.parametrize("design", DESIGNS, ids=range(len(DESIGNS)))
def test_step_functions_give_scalar_models_doubles(design):
    m, sm = scalar_model(design), step_model(design)
    f, t = sm.functions, sm.terms
    for q, dq, T, v in _states(np.random.default_rng(1)):
        assert f["actuation"](*q, *T, t["actuation"]) == m.actuation(*q, *T)
        assert f["passive"](*q, *dq, t["passive"]) == m.passive(*q, *dq)
        assert f["x_t"](q[2], q[3], v, t["x_t"]) == m.x_t(q[2], q[3], v)
        if m.has_friction:
            assert f["actuation_friction"](*q, *dq, v, *T, t["actuation_friction"]) == m.actuation_friction(
                *q, *dq, v, *T
            )


def test_one_source_per_variant_and_the_terms_per_design():
    a, b = step_model(DESIGNS[3]), step_model(DESIGNS[4])
    assert set(a.sources) == set(STEP_TEMPLATES)
    assert a.sources == b.sources and a.terms != b.terms
    assert step_model(PAPER.replace(literal_mp_spring=True)).sources["passive"] != a.sources["passive"]
    for name, src in a.sources.items():
        assert src.startswith(f"def {name}(") and ", _c):" in src.splitlines()[0]


def test_a_frictionless_design_carries_zero_friction_terms_of_the_right_length():
    fric, plain = step_model(DESIGNS[1]), step_model(PAPER)
    assert len(plain.terms["actuation_friction"]) == len(fric.terms["actuation_friction"]) > 0
    assert set(plain.terms["actuation_friction"]) == {0.0}


def test_the_plain_forms_give_the_same_doubles_as_the_hoisted_ones():
    """The fallback for a design whose design-only terms do not evaluate: the plain templates, all
    parameters passed in (the same arithmetic per call instead of once per design)."""
    d = DESIGNS[5]
    values = {n: float(getattr(d, n)) for n in scalar._PARAM_NAMES}
    hoisted = scalar._step_parts((False, False), False)
    plain = scalar._step_parts((False, False), True)
    sm = step_model(d)
    for q, dq, T, v in _states(np.random.default_rng(2), 10):
        for name, args in (("actuation", (*q, *T)), ("passive", (*q, *dq)), ("x_t", (q[2], q[3], v))):
            src, fn, free = plain[name]
            assert fn(*args, tuple(values[n] for n in free)) == hoisted[name][1](*args, sm.terms[name])
