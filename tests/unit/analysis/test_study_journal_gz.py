"""Gzipped study journals (issue 26, item 4): read as they are, refused for appending, damage named."""

from __future__ import annotations

import gzip
import shutil
import subprocess
import sys
from pathlib import Path

import optuna
import pytest

from analysis.study import open_study
from analysis.study._journal import unpacked_journal
from analysis.study._storage import StudyError, resolve_storage


def _journal_study(tmp_path, n=5):
    """A small real journal study (a quadratic objective), gzipped beside itself."""
    plain = tmp_path / "s.journal"
    storage = resolve_storage(f"journal:{plain}", "s")
    study = optuna.create_study(study_name="s", storage=storage, sampler=optuna.samplers.RandomSampler(0))
    study.set_user_attr("note", "kept")
    study.optimize(lambda t: (t.suggest_float("x", -1, 1) - 0.3) ** 2, n_trials=n)
    gz = tmp_path / "s.journal.gz"
    with open(plain, "rb") as src, gzip.open(gz, "wb") as dst:
        shutil.copyfileobj(src, dst)
    return plain, gz


def test_a_gzipped_journal_reads_the_same_trials_as_the_plain_one(tmp_path):
    plain, gz = _journal_study(tmp_path)
    a = open_study("s", f"journal:{plain}", create=False, heartbeat_interval=None)
    b = open_study("s", f"journal:{gz}", create=False, heartbeat_interval=None)
    assert [t.params for t in b.trials] == [t.params for t in a.trials]
    assert [t.value for t in b.trials] == [t.value for t in a.trials]
    assert b.user_attrs == {"note": "kept"}
    # what is written through it goes to the temporary copy, never into the archive
    before = gz.read_bytes()
    b.set_user_attr("cache", 1)
    assert gz.read_bytes() == before
    assert unpacked_journal(gz) != gz and unpacked_journal(gz) == unpacked_journal(gz)  # one copy per process


def test_appending_to_a_gzipped_journal_is_refused_with_the_way_out(tmp_path):
    _, gz = _journal_study(tmp_path, n=1)
    with pytest.raises(StudyError, match=r"gzipped and opens for reading only.*gunzip -k .*s\.journal\.gz"):
        resolve_storage(f"journal:{gz}", "s")  # create=True: an optimize run


def test_a_damaged_or_missing_archive_is_one_clear_error(tmp_path):
    bad = tmp_path / "bad.journal.gz"
    bad.write_bytes(b"not gzip at all\n")
    with pytest.raises(StudyError, match=r"cannot unpack journal file .*bad\.journal\.gz"):
        resolve_storage(f"journal:{bad}", "s", create=False)
    with pytest.raises(StudyError, match=r"does not exist"):
        resolve_storage(f"journal:{tmp_path}/none.journal.gz", "s", create=False)


def test_the_temporary_copy_is_gone_when_the_process_ends(tmp_path):
    _, gz = _journal_study(tmp_path, n=1)
    code = (
        "from analysis.study._journal import unpacked_journal;"
        f"p = unpacked_journal({str(gz)!r}); print(p); assert p.exists()"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    copy = out.strip()
    assert copy.endswith("s.journal")
    assert not Path(copy).exists()
