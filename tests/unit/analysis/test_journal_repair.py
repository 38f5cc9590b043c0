"""Storages after a crash: a torn journal record is dropped before appending; damage is refused by offset."""

from __future__ import annotations

import optuna
import pytest

from analysis.study import AnalyticObjective, StudyError, open_study, optimize
from tendon_model.errors import CrawlergripWarning

optuna.logging.set_verbosity(optuna.logging.WARNING)


def _study(path, n):
    st = f"journal:{path}"
    optimize("j", st, n_trials=n, objective=AnalyticObjective(), prune_infeasible=False)
    return st


def _cut_last_record(path) -> int:
    """Cut the file in the middle of its last record (a crash mid-write); returns the record's offset."""
    data = path.read_bytes()
    start = data.rstrip(b"\n").rfind(b"\n") + 1
    path.write_bytes(data[: start + (len(data) - start) // 2])
    return start


def test_torn_last_record_is_dropped_before_appending(tmp_path):
    path = tmp_path / "j.log"
    st = _study(path, 3)
    at = _cut_last_record(path)
    with pytest.warns(
        CrawlergripWarning, match=rf"dropped a torn last record of journal file .*j\.log .* at byte {at}"
    ):
        s = optimize("j", st, n_trials=5, objective=AnalyticObjective(), prune_infeasible=False)
    assert s.n_complete >= 4
    data = path.read_bytes()
    assert data.endswith(b"\n")
    trials = open_study("j", st).get_trials(deepcopy=False)  # every later command still reads it
    assert len(trials) >= 5 and sorted(t.number for t in trials) == list(range(len(trials)))


def test_reading_leaves_a_torn_journal_untouched(tmp_path):
    path = tmp_path / "j.log"
    st = _study(path, 2)
    _cut_last_record(path)
    before = path.read_bytes()
    assert len(open_study("j", st).get_trials(deepcopy=False)) >= 1
    assert path.read_bytes() == before


def test_damaged_record_is_refused_with_file_and_offset(tmp_path):
    path = tmp_path / "j.log"
    st = _study(path, 2)
    lines = path.read_bytes().splitlines(keepends=True)
    offset = sum(len(x) for x in lines[:2])
    # the old failure: a record appended after a torn one
    lines[2] = lines[2][: len(lines[2]) // 2] + lines[3]
    del lines[3]
    path.write_bytes(b"".join(lines))
    before = path.read_bytes()
    for call in (
        lambda: optimize("j", st, n_trials=4, objective=AnalyticObjective(), prune_infeasible=False),
        lambda: open_study("j", st),
    ):
        with pytest.raises(
            StudyError, match=rf"journal file .*j\.log is damaged at byte {offset} \(record 3"
        ) as e:
            call()
        assert "\n" not in str(e.value)
    assert path.read_bytes() == before  # nothing appended to a damaged journal


def test_other_storage_errors_name_the_storage(tmp_path):
    path = tmp_path / "odd.log"
    path.write_text('{"not": "an optuna record"}\n')
    with pytest.raises(StudyError, match=r"study 'j' on storage journal:.*odd\.log: "):
        open_study("j", f"journal:{path}")


def test_existing_non_database_file_is_not_turned_into_one(tmp_path):
    f = tmp_path / "notes.txt"
    f.write_bytes(b"x")
    with pytest.raises(StudyError, match=r"notes\.txt exists and is not an SQLite database"):
        optimize("s", f"sqlite:///{f}", n_trials=1, objective=AnalyticObjective(), prune_infeasible=False)
    assert f.read_bytes() == b"x"
    empty = tmp_path / "empty.db"
    empty.write_bytes(b"")  # an empty file is an empty database, as SQLite reads it
    s = optimize("s", f"sqlite:///{empty}", n_trials=1, objective=AnalyticObjective(), prune_infeasible=False)
    assert s.n_complete == 1


def test_cli_says_it_repaired_in_one_line(tmp_path, capsys):
    from analysis.cli import main

    path = tmp_path / "j.log"
    st = _study(path, 2)
    _cut_last_record(path)
    argv = ["optimize", "--study", "j", "--storage", st, "--trials", "3"]
    argv += ["--objective", "analytic", "--no-prune"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "torn" in ln]
    assert len(lines) == 1 and lines[0].startswith("crawlergrip: warning: ")
