"""`study show --summary FILE`: a committed summary shown without its storage (issue 26, item 4)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from analysis.cli import main

ROOT = Path(__file__).resolve().parents[3]
SUMMARIES = sorted((ROOT / "studies").glob("*_summary.json"))


def test_there_are_committed_summaries_to_show():
    assert len(SUMMARIES) >= 4


@pytest.mark.parametrize("path", SUMMARIES, ids=lambda p: p.name)
def test_every_committed_summary_shows_its_counts_and_best(path, capsys):
    d = json.loads(path.read_text())
    assert main(["study", "show", "--summary", str(path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"study {d['study_name']}: {d['n_trials']} trials: {d['n_complete']} complete")
    r = d.get("rescore") or {}
    if r.get("status") == "done":  # the named best is the summary's, with its re-scoring table
        assert f"best at reference settings: trial {d['best_trial']} " in out
        for row in r["table"]:
            assert f"  {row['rank']:>4}  {row['trial']:>6}  " in out
    else:
        assert "re-scoring: " in out


def test_json_prints_the_summary_itself(capsys):
    path = ROOT / "studies" / "engines2000_summary.json"
    assert main(["study", "show", "--summary", str(path), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    d = json.loads(path.read_text())
    assert shown["best_trial"] == d["best_trial"] and shown["rescore"]["table"] == d["rescore"]["table"]


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--plot", "figs"], r"--plot needs the study itself"),
        (["--storage", "journal:x.journal"], r"--storage needs the study itself"),
        (["--engines", "pymunk,mujoco"], r"--engines needs the study itself"),
    ],
)
def test_options_that_need_the_study_are_refused_in_one_line(extra, message, capsys, tmp_path):
    path = ROOT / "studies" / "engines2000_summary.json"
    assert main(["study", "show", "--summary", str(path), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert re.search(message, err)


def test_a_file_that_is_not_a_summary_is_one_line_naming_it(tmp_path, capsys):
    bad = tmp_path / "x.json"
    bad.write_text(json.dumps({"study_name": "x"}))
    assert main(["study", "show", "--summary", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "not a study summary (no n_trials, n_complete, config)" in err and str(bad) in err
    bad.write_text("{")
    assert main(["study", "show", "--summary", str(bad)]) == 2
    assert "not a JSON study summary" in capsys.readouterr().err


def test_study_and_summary_exclude_each_other(capsys):
    with pytest.raises(SystemExit) as e:
        main(["study", "show", "--study", "a", "--summary", "b.json"])
    assert e.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err
