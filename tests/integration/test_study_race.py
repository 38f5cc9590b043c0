"""Two optimize runs started together on one SQLite file (issue 27, items 1 and 2), a few times each.

The races of ``bench/study_race.py`` (which measures 20 tries of each, see
bench/results/study_race.md): two runs with different ``--objects`` on one new
study, of which exactly one must run and the other be refused naming the
objects, and two identical runs on a new file, which must both finish. Each
run waits, imports done, for a start file, so the two set up within a
millisecond of each other; on the code before the setup lock 1 in 6 of the
first and 3 in 6 of the second went wrong that way.
"""

from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("study_race", REPO / "bench" / "study_race.py")
race = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("study_race", race)
_spec.loader.exec_module(race)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(race.RACES))
def test_concurrent_runs_on_one_sqlite_file(tmp_path, name):
    for i in range(4):
        d = tmp_path / f"try{i}"
        d.mkdir()
        why = race.RACES[name](d)
        assert why is None, f"try {i + 1}: {why}"
        shutil.rmtree(d)
