"""The compiled loop asked for where it cannot run (no numba, another platform): the Python loop, and why."""

from __future__ import annotations

import pytest

from planar_sim import jit, run_trial
from tendon_model.design import GripperDesign
from tendon_model.errors import CrawlergripWarning


def test_asked_for_where_it_cannot_run_warns_once_and_runs_in_python(monkeypatch):
    monkeypatch.setitem(jit._state, "on", True)
    monkeypatch.setitem(jit._state, "warned", False)
    monkeypatch.setattr(jit, "available", lambda: "numba is not installed")
    steps = jit.stats["steps"]
    with pytest.warns(CrawlergripWarning, match=r"cannot run here \(numba is not installed\)"):
        a = run_trial(GripperDesign.paper_optimum(), "cyl:80", seed=0)
    b = run_trial(GripperDesign.paper_optimum(), "cyl:80", seed=0)  # once: filterwarnings=error would raise
    assert jit.stats["steps"] == steps  # nothing ran compiled
    assert (a.lift_height, a.steps, a.outcome) == (b.lift_height, b.steps, b.outcome)
