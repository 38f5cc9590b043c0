"""Every case of bench/hostile_inputs.py through the real command line: clean, no traceback, no hang."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("hostile_inputs", REPO / "bench" / "hostile_inputs.py")
hostile = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("hostile_inputs", hostile)  # dataclasses look their module up
_spec.loader.exec_module(hostile)

CASES = hostile.cases()


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[f"{c.group}: {c.name}" for c in CASES])
def test_hostile_case_is_handled_cleanly(case):
    o = hostile.run_case(case, REPO, timeout=90.0)
    assert o.kind == "clean", f"{o.kind}: {o.detail}"


def test_the_table_counts_each_kind():
    c = hostile.Case("g", "n", ["design", "show"])
    outcomes = [hostile.Outcome(c, k, 1.0, "x") for k in ("clean", "clean", "traceback", "hang")]
    summary = hostile.table(outcomes).splitlines()
    assert "| **total** | 4 | 2 | 1 | 1 | 0 |" in summary
