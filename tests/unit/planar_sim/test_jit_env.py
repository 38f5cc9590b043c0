"""CRAWLERGRIP_JIT's values and a numba that fails to import (issue 27, item 11); runs without numba."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from planar_sim import jit
from tendon_model.errors import ArgumentError

REPO = Path(__file__).resolve().parents[3]


def _env(**extra: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "CRAWLERGRIP_JIT"}
    return {**env, "PYTHONPATH": str(REPO), **extra}


@pytest.mark.parametrize("value", ["1", "true", "TRUE", "Yes", "on", " On "])
def test_on_values(value):
    assert jit.env_setting(value) is True


@pytest.mark.parametrize("value", ["", "0", "false", "False", "no", "NO", "off", " off ", "auto", " Auto "])
def test_off_values(value):
    """Not on for every trial: off, or auto (on where it pays back, planar_sim.jit.auto)."""
    assert jit.env_setting(value) is False


@pytest.mark.parametrize(
    ("value", "mode"),
    [("1", "on"), ("Yes", "on"), ("0", "off"), ("OFF", "off"), ("", "auto"), ("auto", "auto")],
)
def test_modes(value, mode):
    assert jit.env_mode(value) == mode


@pytest.mark.parametrize("value", ["2", "maybe", "enable", "-1", "offf"])
def test_other_values_are_refused_naming_the_variable(value):
    with pytest.raises(ArgumentError, match=r"CRAWLERGRIP_JIT=.* must be 1, true, yes or on"):
        jit.env_setting(value)


@pytest.mark.parametrize("value", ["false", "off", "no", "OFF"])
def test_an_off_value_in_the_environment_leaves_it_off(value):
    r = subprocess.run(
        [sys.executable, "-c", "from planar_sim import jit; print(jit.enabled())"],
        capture_output=True,
        text=True,
        env=_env(CRAWLERGRIP_JIT=value),
        check=True,
    )
    assert r.stdout.strip() == "False"


def test_the_command_line_refuses_another_value_in_one_line(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "analysis", "design", "show"],
        capture_output=True,
        text=True,
        env=_env(CRAWLERGRIP_JIT="maybe"),
        cwd=tmp_path,
    )
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        "crawlergrip: error: CRAWLERGRIP_JIT='maybe' violates must be 1, true, yes or on (compiled loop) "
        "or 0, false, no, off (Python loop) or auto or empty"
    ]


_BROKEN_NUMBA = r"""
import sys, warnings
sys.modules["numba"] = None  # installed (find_spec finds it) but its import fails
import importlib.util
importlib.util.find_spec = (lambda f: (lambda name, *a: object() if name == "numba" else f(name, *a)))(
    importlib.util.find_spec
)
from planar_sim import jit, run_trial
from planar_sim.protocol import TrialProtocol
from tendon_model.design import GripperDesign
from tendon_model.errors import CrawlergripWarning
assert jit.enabled()
P = TrialProtocol()
d = GripperDesign.paper_optimum()
with warnings.catch_warnings(record=True) as w:
    warnings.simplefilter("always")
    a = run_trial(d, "cyl:80", P, seed=0)
    b = run_trial(d, "cyl:80", P, seed=1)
ours = [str(x.message) for x in w if issubclass(x.category, CrawlergripWarning)]
jit.enable(False)
c = run_trial(d, "cyl:80", P, seed=0)
print(len(ours), ours[0] if ours else "")
print(a.lift_height == c.lift_height, a.outcome == c.outcome)
"""


def test_a_numba_that_fails_to_import_warns_once_and_runs_in_python():
    r = subprocess.run(
        [sys.executable, "-c", _BROKEN_NUMBA],
        capture_output=True,
        text=True,
        env=_env(CRAWLERGRIP_JIT="1"),
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    first, second = r.stdout.strip().splitlines()
    assert first.startswith("1 CRAWLERGRIP_JIT is set but the compiled loop cannot run here (numba failed")
    assert second == "True True"  # the same trial as the Python loop's
