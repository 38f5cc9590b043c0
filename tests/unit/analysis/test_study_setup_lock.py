"""The lock around the setup of a study (issue 27, items 1 and 2): one per folder, released, no file left."""

from __future__ import annotations

import time

import pytest

from analysis.study._storage import StudyError, storage_file, study_setup_lock


def test_a_second_setup_in_the_same_folder_waits_for_the_first(tmp_path):
    spec = f"sqlite:///{tmp_path}/a.db"
    with study_setup_lock(spec, "a"):
        t0 = time.monotonic()
        with pytest.raises(StudyError, match=r"another run has been setting up a study in .* for 0.3 s"):
            with study_setup_lock(f"journal:{tmp_path}/b.log", "b", timeout=0.3):
                pass
        assert time.monotonic() - t0 >= 0.3  # it waited, then gave up
    with study_setup_lock(spec, "a", timeout=0.3):  # released on exit
        pass
    assert list(tmp_path.iterdir()) == []  # no lock file, no database created by the lock


def test_an_error_inside_releases_the_lock(tmp_path):
    spec = f"sqlite:///{tmp_path}/a.db"
    with pytest.raises(RuntimeError):
        with study_setup_lock(spec):
            raise RuntimeError("boom")
    with study_setup_lock(spec, timeout=0.2):
        pass


def test_other_folders_and_storages_do_not_wait(tmp_path):
    (tmp_path / "x").mkdir()
    with study_setup_lock(f"sqlite:///{tmp_path}/a.db"):
        with study_setup_lock(f"sqlite:///{tmp_path}/x/a.db", timeout=0.1):
            pass
        for spec in (":memory:", "postgresql://u@127.0.0.1:9/x", f"sqlite:///{tmp_path}/missing/a.db"):
            with study_setup_lock(spec, timeout=0.1):
                pass


def test_storage_file_of_each_form(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert storage_file(None, "s").name == "s.db"
    assert str(storage_file("sqlite:///r.db")) == "r.db"
    assert str(storage_file("sqlite:////abs/r.db")) == "/abs/r.db"
    assert str(storage_file("journal:/x/j.log")) == "/x/j.log"
    assert str(storage_file("journal:///x/j.log")) == "/x/j.log"
    assert storage_file(":memory:") is None
    assert storage_file("postgresql://u@h/db") is None


def test_a_journal_append_is_not_cut_by_ctrl_c(tmp_path):
    """Ctrl-C during an append is raised after it (item 10: no lock file left behind by an interrupt)."""
    import os
    import signal

    from analysis.study._storage import _journal_backend, _sigint_deferred

    reached = []
    with pytest.raises(KeyboardInterrupt):
        with _sigint_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            reached.append("end of block")  # not interrupted inside
    assert reached == ["end of block"]
    backend = _journal_backend(str(tmp_path / "j.log"))
    backend.append_logs([{"op_code": 0, "worker_id": "w", "study_name": "s", "directions": [1]}])
    assert (tmp_path / "j.log").read_text().count("\n") == 1
    assert not (tmp_path / "j.log.lock").exists()
