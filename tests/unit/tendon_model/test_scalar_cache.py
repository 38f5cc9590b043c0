"""The scalar model's disk cache: same code, same numbers, and no sympy in a process that only simulates."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from tendon_model import scalar
from tendon_model.compiled import _math_template
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.symbolic import DEFAULT_VARIANT

PAPER = GripperDesign.paper_optimum()
STATE = (0.5, 1.0, 0.5, 1.0, 50.0, 20.0)


def _sympy_actuation(d: GripperDesign):
    """eq. 1 of ``d`` as sympy generates it now, without the disk cache."""
    values = {n: float(getattr(d, n)) for n in scalar._PARAM_NAMES}
    return scalar._bind(_math_template("actuation", DEFAULT_VARIANT), values)


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("CRAWLERGRIP_CACHE_DIR", str(tmp_path))
    scalar._templates.cache_clear()
    scalar.scalar_model.cache_clear()
    yield tmp_path
    scalar._templates.cache_clear()
    scalar.scalar_model.cache_clear()


def test_first_use_writes_the_cache_and_later_uses_read_it(fresh_cache):
    scalar.scalar_model(PAPER)
    (entry,) = list(fresh_cache.glob("scalar-00-*.json"))
    data = json.loads(entry.read_text())
    assert set(data["templates"]) == set(scalar.TEMPLATES)
    # the cached text is what sympy generates now
    for name, src in data["templates"].items():
        assert "def _lambdifygenerated" in src, name


def test_cached_code_gives_the_numbers_of_sympy_generated_code_bit_for_bit(fresh_cache):
    scalar.scalar_model(PAPER)  # writes
    scalar._templates.cache_clear()
    scalar.scalar_model.cache_clear()
    rng = np.random.default_rng(3)
    for x in DESIGN_SPACE.sample(4, seed=5, method="lhs"):
        d = GripperDesign.from_vector(x)
        m = scalar.scalar_model(d)  # from the file
        values = {n: float(getattr(d, n)) for n in scalar._PARAM_NAMES}
        act = scalar._bind(_math_template("actuation", DEFAULT_VARIANT), values)
        pas = scalar._bind(_math_template("passive", DEFAULT_VARIANT), values)
        for _ in range(20):
            q = rng.uniform([0, 0.3, 0, 0.3], [2.0, 2.5, 2.0, 2.5]).tolist()
            dq = rng.normal(size=4).tolist()
            T = rng.uniform(0, 100, 2).tolist()
            assert m.actuation(*q, *T) == act(*q, *T)
            assert m.passive(*q, *dq) == pas(*q, *dq)
        assert m.x_ofs == pytest.approx(-d.r_I * d.theta_ofs, rel=1e-12)


def test_a_damaged_entry_is_regenerated(fresh_cache):
    scalar.scalar_model(PAPER)
    (entry,) = list(fresh_cache.glob("scalar-00-*.json"))
    entry.write_text("{not json")
    scalar._templates.cache_clear()
    scalar.scalar_model.cache_clear()
    assert scalar.scalar_model(PAPER).actuation(*STATE) == _sympy_actuation(PAPER)(*STATE)
    assert json.loads(entry.read_text())["key"]  # written again


def test_entry_with_broken_code_falls_back_to_generation(fresh_cache):
    scalar.scalar_model(PAPER)
    (entry,) = list(fresh_cache.glob("scalar-00-*.json"))
    data = json.loads(entry.read_text())
    data["templates"]["actuation"] = "def _lambdifygenerated(:\n"
    entry.write_text(json.dumps(data))
    scalar._templates.cache_clear()
    scalar.scalar_model.cache_clear()
    fresh = scalar._bind(
        _math_template("actuation", DEFAULT_VARIANT),
        {n: float(getattr(PAPER, n)) for n in scalar._PARAM_NAMES},
    )
    assert scalar.scalar_model(PAPER).actuation(0.5, 1.0, 0.5, 1.0, 50.0, 20.0) == fresh(
        0.5, 1.0, 0.5, 1.0, 50.0, 20.0
    )


def test_unwritable_cache_still_works(tmp_path, monkeypatch):
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    monkeypatch.setenv("CRAWLERGRIP_CACHE_DIR", str(blocked / "sub"))
    scalar._templates.cache_clear()
    scalar.scalar_model.cache_clear()
    try:
        assert scalar.scalar_model(PAPER).actuation(*STATE) == _sympy_actuation(PAPER)(*STATE)
        assert not (blocked / "sub").exists()
    finally:
        scalar._templates.cache_clear()
        scalar.scalar_model.cache_clear()


@pytest.mark.slow  # over 10 s
def test_a_simulating_process_imports_no_sympy(fresh_cache):
    env = dict(os.environ, CRAWLERGRIP_CACHE_DIR=str(fresh_cache), CRAWLERGRIP_JIT="0")  # numba imports scipy
    code = (
        "import sys\n"
        "from planar_sim import run_trial\n"
        "r = run_trial('paper', 'cyl:80', seed=0)\n"
        "print(r.steps, 'sympy' in sys.modules, 'scipy' in sys.modules)\n"
    )
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    second = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    steps1, sympy1, _ = first.stdout.split()
    steps2, sympy2, scipy2 = second.stdout.split()
    assert sympy1 == "True"  # the first process generated the code
    assert (sympy2, scipy2) == ("False", "False")  # the second only read it
    assert steps1 == steps2


@pytest.mark.slow  # three processes, one score on two workers
def test_a_score_on_two_workers_imports_no_sympy(fresh_cache):
    """score_design binds the model before its pool forks, through the sympy-free path."""
    env = dict(os.environ, CRAWLERGRIP_CACHE_DIR=str(fresh_cache), CRAWLERGRIP_JIT="0")  # numba imports scipy
    warm = "from planar_sim import run_trial\nrun_trial('paper', 'cyl:80', seed=0)\n"
    subprocess.run([sys.executable, "-c", warm], env=env, capture_output=True, text=True, check=True)
    code = (
        "import sys\n"
        "from analysis import score_design\n"
        "from tendon_model import GripperDesign\n"
        "if __name__ == '__main__':\n"
        "    s = score_design(GripperDesign.paper_optimum(), ['cyl:80', 'box:50x10'], trials=2, workers=2)\n"
        "    print(s.n_invalid, 'sympy' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["0", "False"]


@pytest.mark.parametrize("variant", [(False, False), (True, False)])
def test_design_only_terms_bound_once_give_the_generated_numbers_bit_for_bit(variant):
    """Hoisting the design-only arithmetic out of the step functions changes no double.

    Every template is compared with the code as sympy generated it (``_Template.plain``),
    over sampled designs with and without friction and random states, including angles
    and speeds of both signs, zero tensions and the slider's pieces.
    """
    templates = scalar._templates(variant)
    assert any(t.names for t in templates.values())  # something was moved out, or the test proves nothing
    rng = np.random.default_rng(11)
    args = {
        "actuation": lambda: [*rng.uniform(-0.5, 2.5, 4), *rng.uniform(0, 100, 2)],
        "passive": lambda: [*rng.uniform(-0.5, 2.5, 4), *rng.normal(size=4)],
        "x_t": lambda: [*rng.uniform(-0.5, 2.5, 2), rng.normal() * 0.05],
        "slider": lambda: [rng.uniform(-0.01, 0.06)],
        "actuation_friction": lambda: [
            *rng.uniform(-0.5, 2.5, 4),
            *rng.normal(size=5) * 0.1,
            *rng.uniform(0, 100, 2),
        ],
        "x_offset": lambda: [],
    }
    assert set(args) == set(scalar.TEMPLATES)
    designs = [GripperDesign.from_vector(x) for x in DESIGN_SPACE.sample(6, seed=2, method="lhs")]
    designs += [d.replace(mu_t=0.2, F_sl=1.5, tau_f=0.01) for d in designs[:3]]
    for d in designs:
        values = {n: float(getattr(d, n)) for n in scalar._PARAM_NAMES}
        for name, t in templates.items():
            fast = scalar._bind(t, values)
            plain = scalar._bind(t.plain, values)
            for _ in range(25):
                a = [float(v) for v in args[name]()]
                assert fast(*a) == plain(*a), (name, d, a)
