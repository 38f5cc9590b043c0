"""Storage files checked before a study touches them, and storage errors that name the storage.

Optuna's journal file (``journal:PATH``) is a list of JSON records, one per
line, each appended with one write. A crash in the middle of a write leaves
a torn last line; Optuna reads past it, but the next append lands after the
partial line, the two fuse into one line that is no longer JSON, and from
then on every read of the study fails. :func:`check_journal_file` finds a
torn last record before anything is appended, drops it (under the journal's
own lock) and says so with a :class:`~tendon_model.errors.CrawlergripWarning`;
any other record that is not JSON makes it refuse with the file's name and
the record's byte offset, so no command appends to a damaged journal.

:func:`check_sqlite_file` refuses to open as a study database an existing
file that is not one (SQLite would otherwise turn it into a database).

:func:`names_storage` wraps a function that opens a storage so that any
error it lets through (a driver's, SQLAlchemy's, Optuna's) becomes one
:class:`analysis.study.StudyError` line that names the storage, with its
secrets redacted.
"""

from __future__ import annotations

import functools
import inspect
import json
import os
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from tendon_model.errors import CrawlergripError, CrawlergripWarning

from .redact import redact_text, redact_url

__all__ = ["check_journal_file", "check_sqlite_file", "names_storage", "sqlite_path"]

#: The first 16 bytes of every SQLite 3 database file.
SQLITE_HEADER = b"SQLite format 3\x00"

F = TypeVar("F", bound=Callable[..., Any])


def _error(msg: str) -> CrawlergripError:
    from .study import StudyError

    return StudyError(msg)


def _first_bad_record(data: bytes) -> tuple[int, int, str] | None:
    """(byte offset, record number from 1, reason) of the first complete line that is not a JSON record."""
    offset = 0
    for number, line in enumerate(data.splitlines(keepends=True), start=1):
        try:
            rec = json.loads(line)
        except (ValueError, RecursionError) as e:
            reason = e.msg if isinstance(e, json.JSONDecodeError) else type(e).__name__
            return offset, number, reason
        if not isinstance(rec, dict):
            return offset, number, f"a record must be a JSON object, not {type(rec).__name__}"
        offset += len(line)
    return None


def check_journal_file(path: str | Path, storage: str, repair: bool = True) -> str | None:
    """Check an Optuna journal file; drop a torn last record when ``repair``.

    Parameters
    ----------
    path : str or Path
        The journal file (need not exist: a new journal is fine).
    storage : str
        The storage text as given (``journal:PATH``), for messages.
    repair : bool
        Drop a torn last record (a line without its newline, left by a crash
        mid-write) before anything is appended. False (read-only use): leave
        the file as it is; Optuna's reader ignores a torn last line.

    Returns
    -------
    str or None
        The note that was also issued as a warning when a record was
        dropped, else None.

    Raises
    ------
    StudyError
        The path is not a regular file, cannot be read, or a complete record
        is not a JSON object: the message names the file, the record and its
        byte offset.
    """
    p = Path(path)
    if not p.exists():
        return None
    if not p.is_file():
        raise _error(f"storage {redact_url(storage)}: journal {p} is not a regular file")
    data = p.read_bytes()
    torn_at = None if not data or data.endswith(b"\n") else data.rfind(b"\n") + 1
    complete = data if torn_at is None else data[:torn_at]
    bad = _first_bad_record(complete)
    if bad is not None:
        offset, number, reason = bad
        raise _error(
            f"storage {redact_url(storage)}: journal file {p} is damaged at byte {offset} "
            f"(record {number}: {reason}); the {number - 1} records before it are intact; "
            "refusing to read or append to it (keep a copy, then cut the file at that byte to "
            "recover the records before it)"
        )
    if torn_at is None or not repair:
        return None
    from optuna.storages.journal import JournalFileSymlinkLock

    lock = JournalFileSymlinkLock(str(p))  # the lock Optuna's own writers take
    lock.acquire()
    try:
        data = p.read_bytes()  # again, under the lock: another process may have repaired it
        if not data or data.endswith(b"\n"):
            return None
        torn_at = data.rfind(b"\n") + 1
        n = len(data) - torn_at
        with open(p, "rb+") as f:
            f.truncate(torn_at)
            f.flush()
            os.fsync(f.fileno())
    finally:
        lock.release()
    note = (
        f"storage {redact_url(storage)}: dropped a torn last record of journal file {p} "
        f"({n} bytes at byte {torn_at}, left by a crash mid-write); the records before it are intact"
    )
    warnings.warn(note, CrawlergripWarning, stacklevel=2)
    return note


def sqlite_path(url: str) -> Path | None:
    """The database file of a ``sqlite:///PATH[?query]`` URL (None for ``sqlite://`` in memory)."""
    from urllib.parse import unquote, urlsplit

    parts = urlsplit(url)
    if not parts.scheme.startswith("sqlite") or not parts.path or parts.path == "/":
        return None
    path = unquote(parts.path[1:])  # sqlite:///rel.db -> "rel.db", sqlite:////abs.db -> "/abs.db"
    return None if path in ("", ":memory:") else Path(path)


def check_sqlite_file(url: str, create: bool = True) -> None:
    """Refuse an existing file that is not an SQLite database (SQLite would turn it into one).

    Parameters
    ----------
    url : str
        ``sqlite:///PATH`` (a query string is allowed).
    create : bool
        False: a missing file is an error too (reading a study).

    Raises
    ------
    StudyError
        Naming the storage and why.
    """
    p = sqlite_path(url)
    if p is None:
        return
    shown = redact_url(url)
    if not p.exists():
        if not create:
            raise _error(f"storage {shown}: database file {p} does not exist")
        return
    if not p.is_file():
        raise _error(f"storage {shown}: {p} is not a regular file")
    try:
        with open(p, "rb") as f:
            head = f.read(len(SQLITE_HEADER))
    except OSError as e:
        raise _error(f"storage {shown}: cannot read {p}: {e.strerror or type(e).__name__}") from None
    if head and head != SQLITE_HEADER:
        raise _error(
            f"storage {shown}: {p} exists and is not an SQLite database ({p.stat().st_size} bytes "
            "without the SQLite header); refusing to turn it into one"
        )


def _storage_of(fn: Callable, args: tuple, kwargs: dict) -> tuple[str, str | None]:
    sig = inspect.signature(fn)
    try:
        bound = sig.bind_partial(*args, **kwargs)
    except TypeError:
        return "", None
    name = bound.arguments.get("study_name", "")
    return str(name), bound.arguments.get("storage")


def names_storage(fn: F) -> F:
    """Decorate a function of ``(study_name, storage, ...)``: errors it lets through name the storage.

    A :class:`~tendon_model.errors.CrawlergripError` (already one clear
    line), an ``OSError`` (the CLI prints it with its file name),
    ``KeyboardInterrupt`` and ``SystemExit`` pass unchanged; any other
    exception becomes a :class:`analysis.study.StudyError` ``study NAME on
    storage URL: Type: first line`` (secrets redacted), chained to the
    original for a traceback in the API.
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except (CrawlergripError, OSError):  # already one line; a file error names its file
            raise
        except Exception as e:
            from .study import default_storage

            name, storage = _storage_of(fn, args, kwargs)
            try:
                spec = storage if storage is not None else default_storage(name)
            except CrawlergripError:
                spec = "(default)"
            text = str(e).strip()
            first = text.splitlines()[0] if text else type(e).__name__
            first = redact_text(first, str(spec))
            raise _error(
                f"study {name!r} on storage {redact_url(str(spec))}: {type(e).__name__}: {first}"
            ) from e

    return wrapper  # type: ignore[return-value]
