"""One redaction for every storage URL crawlergrip prints: userinfo passwords and secret query values."""

from __future__ import annotations

import pytest

from analysis.redact import redact_text, redact_url


@pytest.mark.parametrize(
    "url, shown",
    [
        (
            "postgresql://crawler:s3cret@db.example.org:5432/studies",
            "postgresql://crawler:***@db.example.org:5432/studies",
        ),
        # a password with '@' (the report's old redaction split at the first '@' and showed "ss@db...")
        (
            "postgresql://crawler:p@ss@db.example.org:5432/studies",
            "postgresql://crawler:***@db.example.org:5432/studies",
        ),
        (
            "postgresql://crawler:p@ss:w/rd@db.example.org/studies",
            "postgresql://crawler:***@db.example.org/studies",
        ),
        ("postgresql://crawler:s%40cret@db/x", "postgresql://crawler:***@db/x"),
        (
            "postgresql://crawler@db/x?password=hunter2&sslmode=require",
            "postgresql://crawler@db/x?password=***&sslmode=require",
        ),
        (
            "postgresql://db/x?sslmode=require&access_token=abc%2Fdef",
            "postgresql://db/x?sslmode=require&access_token=***",
        ),
        ("mysql+pymysql://u@h/x?PASSWD=a&Api-Key=b", "mysql+pymysql://u@h/x?PASSWD=***&Api-Key=***"),
        ("sqlite:///x.db?password=abc", "sqlite:///x.db?password=***"),
        ("u:pw@host/db", "u:***@host/db"),  # not understood as a storage, still not printed
        ("postgresql://crawler@db.example.org/studies", "postgresql://crawler@db.example.org/studies"),
        ("sqlite:///studies.db", "sqlite:///studies.db"),
        ("sqlite:///dir/a@b.db", "sqlite:///dir/a@b.db"),
        ("journal:/tmp/x.log", "journal:/tmp/x.log"),
        (":memory:", ":memory:"),
    ],
)
def test_redact_url(url, shown):
    assert redact_url(url) == shown


def test_unparsable_url_with_userinfo_is_hidden_whole():
    assert redact_url("postgresql://u:pw@[::1:5432/x") == "***"


def test_report_hides_the_user_too():
    from analysis.report.sections.study import _redact

    assert _redact("postgresql://crawler:p@ss@db.example.org/s") == "postgresql://***@db.example.org/s"
    assert _redact(None) == "the default storage"


def test_redact_text_removes_each_secret():
    url = "postgresql://u:hunter2@h/x?token=tok3n"
    msg = f"could not connect to {url}: password 'hunter2' rejected; token tok3n expired"
    out = redact_text(msg, url)
    assert "hunter2" not in out and "tok3n" not in out and "postgresql://u:***@h/x?token=***" in out


def test_summary_record_and_errors_use_it(tmp_path):
    from analysis.study import AnalyticObjective, StudyError, StudyRecord, optimize, resolve_storage

    st = f"sqlite:///{tmp_path}/r.db?password=hunter2"
    with pytest.warns(Warning):  # SQLAlchemy: the sqlite driver ignores the query argument
        s = optimize("r", st, n_trials=1, objective=AnalyticObjective(), prune_infeasible=False)
        rec = StudyRecord.load("r", st, importance="none", n_boot=0)
    assert "hunter2" not in s.storage and s.storage.endswith("r.db?password=***")
    assert "hunter2" not in str(rec.to_dict())
    with pytest.raises(StudyError) as e:
        resolve_storage("nosuchdb://user:p@ss@localhost/x?token=t0k")
    assert "p@ss" not in str(e.value) and "ss@" not in str(e.value) and "t0k" not in str(e.value)
    with pytest.raises(StudyError) as e:
        resolve_storage("user:hunter2@localhost")
    assert "hunter2" not in str(e.value)


@pytest.mark.slow  # over 10 s
def test_cli_prints_no_query_password(tmp_path, capsys):
    import warnings

    from analysis.cli import main

    argv = ["optimize", "--study", "c", "--storage", f"sqlite:///{tmp_path}/c.db?password=hunter2"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main([*argv, "--trials", "1", "--objective", "analytic", "--no-prune"]) == 0
    out = capsys.readouterr()
    assert "hunter2" not in out.out + out.err and "password=***" in out.out


@pytest.mark.parametrize(
    "url", ["postgresql://crawler:p@ss@127.0.0.1:9/x", "postgresql://crawler:p/ss@127.0.0.1:9/x"]
)
def test_raw_at_or_slash_in_a_password_is_refused_before_connecting(url):
    """A driver would split at the first '@', take 'ss@127.0.0.1' for the host and print it."""
    from analysis.study import StudyError, resolve_storage

    with pytest.raises(StudyError, match="percent-encoded") as e:
        resolve_storage(url)
    assert "ss@" not in str(e.value) and "p/ss" not in str(e.value) and "p@ss" not in str(e.value)
