"""Today's trial fingerprints, paper-design scores and ``--json`` outputs equal the recorded ones.

The reference, ``golden/golden.json``, was recorded by ``golden/outputs.py --record``
on the code before the clean-up of ``analysis/`` (issue 15): the clean-up must not
change a single number. It was re-recorded once, after the clean-up, for two
intended changes and nothing else (121 values, listed in the commit): the
confidence intervals of ``sensitivity --method sobol`` at seed 0, which were random
before (SALib seeds its bootstrap only for a truthy seed; ``sobol_indices`` now
passes a seeded generator), and three ``NaN`` tokens of ``sensitivity --method
friction --json``, which is not JSON, now ``null``. Wall times, versions and machine paths are removed on
both sides. Re-recorded a second time for version 0.3, whose default protocol has 20
solver iterations instead of 10: every trial fingerprint and simulated score changed, and
nothing computed without the simulator.

Simulated values (trial fingerprints, scores, ``simulate``, ``score``, the simulation
study) are compared exactly: the simulation is scalar Python and Chipmunk, deterministic,
and the same on an Intel Xeon and an AMD EPYC (checked: the 0.2 record matched on both).
Values computed by vectorized NumPy, SciPy or CasADi (sensitivity, calibration,
screening, statics, the analytic optimizer) are compared to a relative 1e-8: their
kernels are chosen by the CPU's instruction set, and the two machines differed in the
last bits (up to 2e-10 relative in the finite-difference gradients of ``sensitivity
--method local``, 1e-15 elsewhere); a refactoring that changes a formula moves them by
far more.
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path
from typing import Any

import pytest

HERE = Path(__file__).resolve().parent / "golden"


def _load_outputs_module():
    spec = importlib.util.spec_from_file_location("golden_outputs", HERE / "outputs.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


#: Outputs computed by vectorized NumPy/SciPy/CasADi kernels, compared to a relative ``RTOL``.
TOLERANT = (
    "/cli/sensitivity",
    "/cli/calibrate",
    "/cli/screen",
    "/cli/statics",
    "/cli/design",
    "/cli/optimize analytic",
)
RTOL = 1e-8


def _close(a: float, b: float, path: str) -> bool:
    if not path.startswith(TOLERANT):
        return a == b
    return abs(a - b) <= RTOL * max(abs(a), abs(b))


def _differences(a: Any, b: Any, path: str = "") -> list[str]:
    """Every place where ``a`` (recorded) and ``b`` (today) differ, as readable lines."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in b:
                out.append(f"{path}/{k}: missing today")
            elif k not in a:
                out.append(f"{path}/{k}: new today ({json.dumps(b[k])[:80]})")
            else:
                out += _differences(a[k], b[k], f"{path}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items recorded, {len(b)} today"]
        pairs = enumerate(zip(a, b, strict=True))
        return [d for i, (x, y) in pairs for d in _differences(x, y, f"{path}[{i}]")]
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return []
    if isinstance(a, float) and isinstance(b, float) and _close(a, b, path):
        return []
    if a != b or type(a) is not type(b):
        return [f"{path}: recorded {json.dumps(a)[:80]}, today {json.dumps(b)[:80]}"]
    return []


def test_differences_finds_a_changed_number():
    # the comparison itself must be able to fail
    assert _differences({"a": [1.0, {"b": 2.0}]}, {"a": [1.0, {"b": 2.0000000001}]}) == [
        "/a[1]/b: recorded 2.0, today 2.0000000001"
    ]
    assert _differences({"a": 1}, {"a": 1.0}) != []
    assert _differences({"a": 1}, {}) == ["/a: missing today"]
    # the tolerance holds only for the vectorized outputs, and only to 1e-8
    assert _differences({"cli": {"statics": 1.0}}, {"cli": {"statics": 1.0 + 1e-12}}) == []
    assert _differences({"cli": {"statics": 1.0}}, {"cli": {"statics": 1.0 + 1e-6}}) != []
    assert _differences({"cli": {"score": 1.0}}, {"cli": {"score": 1.0 + 1e-12}}) != []


@pytest.mark.slow
def test_outputs_equal_the_recorded_ones():
    mod = _load_outputs_module()
    recorded = json.loads(mod.GOLDEN.read_text())
    today = json.loads(json.dumps(mod.collect(), sort_keys=True, allow_nan=True))
    diffs = _differences(recorded, today)
    assert not diffs, f"{len(diffs)} differences from {mod.GOLDEN.name}:\n" + "\n".join(diffs[:40])
