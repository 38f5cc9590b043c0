"""When the compiled loop runs: where its start-up is paid back (auto), or as CRAWLERGRIP_JIT forces.

Each case runs in a fresh process: the setting is read when planar_sim.jit is first imported.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from planar_sim import jit

REPO = Path(__file__).resolve().parents[3]

needs_numba = pytest.mark.skipif(bool(jit.available()), reason=jit.available() or "available")


def _run(code: str, jit_env: str | None) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k != "CRAWLERGRIP_JIT"}
    env["PYTHONPATH"] = str(REPO)
    if jit_env is not None:
        env["CRAWLERGRIP_JIT"] = jit_env
    r = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env, timeout=600
    )
    assert r.returncode == 0, r.stderr[-3000:]
    return r.stdout.split()


_AUTO = """
    import warnings
    warnings.simplefilter("error")
    from planar_sim import jit, run_trial
    print(jit.mode(), jit.enabled())
    run_trial("paper", "cyl:80", seed=0)
    print(jit.stats["steps"])  # one trial: the Python loop
    print(jit.auto(jit.PAYBACK_TRIALS - 1), jit.auto(jit.PAYBACK_TRIALS))
    r = run_trial("paper", "cyl:80", seed=0)
    print(jit.stats["steps"] == r.steps)
"""


@needs_numba
def test_auto_is_the_default_and_turns_on_where_enough_trials_follow():
    assert _run(_AUTO, None) == ["auto", "False", "0", "False", "True", "True"]
    assert _run(_AUTO, "auto")[:2] == ["auto", "False"]


@needs_numba
@pytest.mark.parametrize("value", ["0", "off"])
def test_off_in_the_environment_wins_over_auto(value):
    code = """
        from planar_sim import jit
        from analysis.study._workers import _compiled_loop
        print(jit.mode(), jit.auto(float("inf")))
        with _compiled_loop(True):
            print(jit.enabled())
    """
    assert _run(code, value) == ["off", "False", "False"]


@needs_numba
def test_on_in_the_environment_runs_every_trial_compiled():
    code = """
        from planar_sim import jit, run_trial
        r = run_trial("paper", "cyl:80", seed=0)
        print(jit.mode(), jit.enabled(), jit.stats["steps"] == r.steps)
    """
    assert _run(code, "1") == ["on", "True", "True"]


_BATCH = """
    import numpy as np
    from planar_sim import jit
    from analysis.batch import evaluate_batch

    class Score:
        '''Stands in for a score function: its config says 7 objects x 4 trials per row.'''
        def config(self):
            return {{"kind": "score", "objects": ["cyl:80"] * 7, "trials": 4}}
        def __call__(self, x):
            return np.array([float(jit.enabled())])

    few = evaluate_batch(Score(), np.zeros((1, 8)), workers=1)  # 28 trials: not paid back
    many = evaluate_batch(Score(), np.ones((3, 8)), workers=1)  # 84 trials in this process
    print(few[0, 0], many[:, 0].min(), {print_plain})
"""


@needs_numba
def test_batch_scoring_turns_it_on_where_the_trials_pay_back():
    plain = "evaluate_batch(lambda x: np.array([float(jit.enabled())]), np.zeros((2, 8)), workers=1)[0, 0]"
    out = _run(_BATCH.format(print_plain=plain), None)
    assert out[:2] == ["0.0", "1.0"]
    out = _run(_BATCH.format(print_plain="jit.mode()"), "0")
    assert out == ["0.0", "0.0", "off"]


def test_auto_without_numba_stays_off_silently(monkeypatch):
    monkeypatch.setitem(jit._state, "mode", "auto")
    monkeypatch.setitem(jit._state, "on", False)
    monkeypatch.setitem(jit._state, "bad", None)
    monkeypatch.setattr(jit, "available", lambda: "numba is not installed")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert jit.auto(float("inf")) is False
        with jit.auto_while(float("inf")) as on:
            assert on is False
    assert not jit.enabled()


def test_a_single_simulate_stays_in_python():
    code = """
        import sys
        from analysis.cli import main
        assert main(["simulate", "--object", "cyl:20", "--json"]) == 0
        print("numba" in sys.modules)
    """
    assert _run(code, None)[-1] == "False"  # the Python loop: numba never imported
