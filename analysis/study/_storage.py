"""Where a study lives: storage URLs, checked storage files, opening a study.

:func:`resolve_storage` turns a short text (``None``, ``journal:PATH``,
``:memory:``, a database URL) into an Optuna storage; :func:`open_study`
loads (or creates) a study in it. Without an explicit storage the study lives
in ``sqlite:///<study_name>.db`` in the working directory, so the name is then
a file name: only letters, digits and ``_ . -`` are allowed (no path
separators).

Storage files are checked before a study touches them. Optuna's journal file
(``journal:PATH``) is a list of JSON records, one per line, each appended with
one write. A crash in the middle of a write leaves a torn last line; Optuna
reads past it, but the next append lands after the partial line, the two fuse
into one line that is no longer JSON, and from then on every read of the study
fails. :func:`check_journal_file` finds a torn last record before anything is
appended, drops it (under the journal's own lock) and says so with a
:class:`~tendon_model.errors.CrawlergripWarning`; any other record that is not
JSON makes it refuse with the file's name and the record's byte offset, so no
command appends to a damaged journal. :func:`check_sqlite_file` refuses to open
as a study database an existing file that is not one (SQLite would otherwise
turn it into a database).

:func:`study_setup_lock` makes the setting up of a study one step among the
processes of one machine: while a run creates the database schema, creates or
loads the study and checks or records its settings (``optimize``'s "created
with objects=..." check), it holds an exclusive ``flock`` on the folder of the
SQLite or journal file, so two runs started together can neither both create
the schema (SQLite's "table studies already exists") nor both find a study
without settings and record their own (two objectives in one study).

:func:`names_storage` wraps a function that opens a storage so that any error
it lets through (a driver's, SQLAlchemy's, Optuna's) becomes one
:class:`StudyError` line that names the storage, with its secrets redacted.
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import json
import os
import re
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

from tendon_model.errors import CrawlergripError, CrawlergripWarning, UnknownKeyError

from .._util import redact_text, redact_url
from ..redact import unencoded_userinfo
from ._journal import _backend_class, _journal_backend, _sigint_deferred  # noqa: F401 (re-exported)

__all__ = [
    "StudyError",
    "check_study_file_name",
    "default_storage",
    "resolve_storage",
    "open_study",
    "check_journal_file",
    "check_sqlite_file",
    "names_storage",
    "sqlite_path",
    "storage_file",
    "study_setup_lock",
    "SETUP_LOCK_TIMEOUT",
]

_STORAGE_FORMS = (
    "sqlite:///PATH",
    "journal:PATH",
    "postgresql://USER@HOST:PORT/DB (any SQLAlchemy URL)",
    ":memory:",
)
#: Characters a study name may have when it names the default SQLite file.
_FILE_NAME_RE = re.compile(r"[A-Za-z0-9_.\-]+")
#: The first 16 bytes of every SQLite 3 database file.
SQLITE_HEADER = b"SQLite format 3\x00"

#: Longest wait for another run's setup of a study in the same folder, s.
SETUP_LOCK_TIMEOUT: float = 120.0

F = TypeVar("F", bound=Callable[..., Any])


class StudyError(CrawlergripError):
    """A study cannot be created, opened or run as asked (storage, budget, configuration)."""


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
        raise StudyError(f"storage {redact_url(storage)}: journal {p} is not a regular file")
    data = p.read_bytes()
    torn_at = None if not data or data.endswith(b"\n") else data.rfind(b"\n") + 1
    complete = data if torn_at is None else data[:torn_at]
    bad = _first_bad_record(complete)
    if bad is not None:
        offset, number, reason = bad
        raise StudyError(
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
            raise StudyError(f"storage {shown}: database file {p} does not exist")
        return
    if not p.is_file():
        raise StudyError(f"storage {shown}: {p} is not a regular file")
    try:
        with open(p, "rb") as f:
            head = f.read(len(SQLITE_HEADER))
    except OSError as e:
        raise StudyError(f"storage {shown}: cannot read {p}: {e.strerror or type(e).__name__}") from None
    if head and head != SQLITE_HEADER:
        raise StudyError(
            f"storage {shown}: {p} exists and is not an SQLite database ({p.stat().st_size} bytes "
            "without the SQLite header); refusing to turn it into one"
        )


def storage_file(spec: str | None, study_name: str = "study") -> Path | None:
    """The local file a storage lives in (SQLite database or journal), or None (memory, a server).

    Parameters
    ----------
    spec : str or None
        A storage in the forms of :func:`resolve_storage` (None: the default
        ``sqlite:///<study_name>.db``).
    study_name : str
        Name for the default SQLite file.
    """
    spec = default_storage(study_name) if spec is None else str(spec).strip()
    if spec.startswith("journal:"):
        path = spec[len("journal:") :]
        path = path[2:] if path.startswith("//") else path
        return Path(path) if path else None
    if spec.startswith("sqlite:"):
        return sqlite_path(spec)
    return None


@contextlib.contextmanager
def study_setup_lock(
    spec: str | None, study_name: str = "study", timeout: float = SETUP_LOCK_TIMEOUT
) -> Iterator[None]:
    """Hold an exclusive lock, among the processes of this machine, while a study is set up.

    For a SQLite or journal file the lock is an ``flock`` on the folder that
    holds it (no lock file is left behind, and the database file itself is not
    opened: closing another descriptor of it would drop SQLite's own locks).
    Hold it from opening the storage (which creates the schema of a new
    database) until the study's settings are checked or recorded. For a
    server database or memory it does nothing: a server's own transactions
    order the creation of a study (one of two creators gets
    ``DuplicatedStudyError`` and loads it).

    Parameters
    ----------
    spec : str or None
        The storage (see :func:`resolve_storage`).
    study_name : str
        Name for the default SQLite file.
    timeout : float
        Longest wait for another process's setup, s.

    Raises
    ------
    StudyError
        The lock was not free within ``timeout`` seconds.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    p = storage_file(spec, study_name)
    folder = None if p is None else (p.parent if str(p.parent) else Path("."))
    if folder is None or not folder.is_dir():
        yield  # nothing to lock, or a missing folder that resolve_storage reports
        return
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        yield  # an unreadable folder: opening the storage will say so
        return
    try:
        deadline = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    raise StudyError(
                        f"storage {redact_url(str(spec))}: another run has been setting up a study in "
                        f"{folder} for {timeout:g} s; try again when it has started"
                    ) from None
                time.sleep(0.02)
            except OSError:  # a file system without flock: no lock (as before)
                break
        yield
    finally:
        os.close(fd)  # releases the lock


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
            name, storage = _storage_of(fn, args, kwargs)
            try:
                spec = storage if storage is not None else default_storage(name)
            except CrawlergripError:
                spec = "(default)"
            text = str(e).strip()
            first = text.splitlines()[0] if text else type(e).__name__
            first = redact_text(first, str(spec))
            raise StudyError(
                f"study {name!r} on storage {redact_url(str(spec))}: {type(e).__name__}: {first}"
            ) from e

    return wrapper  # type: ignore[return-value]


def check_study_file_name(study_name: str) -> str:
    """A study name that can be used as a file name, or a :class:`StudyError` saying why not.

    Parameters
    ----------
    study_name : str
        Only letters, digits, ``_``, ``.`` and ``-`` (no path separators, no
        spaces), not ``.`` or ``..``.

    Returns
    -------
    str
        ``study_name`` unchanged.
    """
    name = str(study_name)
    if not _FILE_NAME_RE.fullmatch(name) or name in (".", ".."):
        raise StudyError(
            f"study name {name!r} cannot name the default storage file sqlite:///<name>.db: "
            "use only letters, digits and _ . - (no path separators), or give --storage"
        )
    return name


def default_storage(study_name: str) -> str:
    """The storage used when none is given: ``sqlite:///<study_name>.db`` in the working directory.

    Raises :class:`StudyError` when the name is not a plain file name (see
    :func:`check_study_file_name`).
    """
    return f"sqlite:///{check_study_file_name(study_name)}.db"


def resolve_storage(
    spec: str | None,
    study_name: str = "study",
    *,
    heartbeat_interval: int | None = 30,
    grace_period: int | None = None,
    create: bool = True,
) -> Any:
    """An Optuna storage from a short text form.

    Parameters
    ----------
    spec : str or None
        ``None``: ``sqlite:///<study_name>.db``; ``journal:PATH``: Optuna's
        journal file (several processes on one machine); ``:memory:``: in
        memory (one process); anything with ``://``: a SQLAlchemy database
        URL (``sqlite:///PATH``, ``postgresql://user@host:port/db``, ...).
    study_name : str
        Name for the default SQLite file.
    heartbeat_interval : int, optional
        RDB storages only: seconds between a running trial's heartbeats
        (``None`` turns the heartbeat off).
    grace_period : int, optional
        RDB storages only: seconds without heartbeat after which a running
        trial is failed; default ``4 * heartbeat_interval``.
    create : bool
        False: refuse to create a missing SQLite or journal file (for reading).

    Returns
    -------
    optuna.storages.BaseStorage
    """
    import optuna

    spec = default_storage(study_name) if spec is None else str(spec).strip()
    if spec in (":memory:", "memory"):
        return optuna.storages.InMemoryStorage()
    if spec.startswith("journal:"):
        path = spec[len("journal:") :]
        if path.startswith("//"):
            path = path[2:]
        if not path:
            raise StudyError("storage 'journal:' needs a file path, e.g. journal:/tmp/study.log")
        p = Path(path)
        if not create and not p.exists():
            raise StudyError(f"storage {spec}: journal file {p} does not exist")
        if not p.parent.exists():
            raise StudyError(f"storage {spec}: folder {p.parent} does not exist")
        if path.endswith(".gz"):
            p = _gzipped_journal(p, spec, create)
        check_journal_file(p, spec, repair=create)  # a torn last record is dropped before any append
        return optuna.storages.JournalStorage(_journal_backend(str(p)))
    if "://" not in spec:
        raise StudyError(
            f"storage {redact_url(spec)!r} is not understood; use one of: {', '.join(_STORAGE_FORMS)}"
        )
    if unencoded_userinfo(spec):
        raise StudyError(
            f"storage {redact_url(spec)}: the user name or password holds a raw '@' or '/'; "
            "write them percent-encoded (%40, %2F), as database URLs require"
        )
    if spec.startswith("sqlite:"):
        if sqlite_path(spec) is None:
            # Each SQLAlchemy connection (Optuna's heartbeat thread, every worker) would get its own
            # empty in-memory database: trials vanish or fail with "Record does not exist".
            raise StudyError(
                f"storage {redact_url(spec)} is an in-memory SQLite database, which each connection "
                "sees empty; use ':memory:' (one process, nothing kept) or sqlite:///FILE"
            )
        check_sqlite_file(spec, create=create)  # not a database: refused, never turned into one
    spec = _postgres_driver(spec)
    kwargs: dict[str, Any] = {}
    if spec.startswith("sqlite"):
        # Several processes on one SQLite file wait for each other's writes.
        kwargs["engine_kwargs"] = {"connect_args": {"timeout": 60}}
    if heartbeat_interval is not None:
        kwargs["heartbeat_interval"] = int(heartbeat_interval)
        kwargs["grace_period"] = int(grace_period if grace_period is not None else 4 * heartbeat_interval)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return optuna.storages.RDBStorage(spec, **kwargs)
    except Exception as e:  # driver missing, server down, bad URL: say so in one line
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        first = redact_text(first, spec)
        raise StudyError(f"cannot open storage {redact_url(spec)}: {type(e).__name__}: {first}") from None


def _gzipped_journal(p: Path, spec: str, create: bool) -> Path:
    """A gzipped journal's unpacked copy for reading (``create`` False); refused for appending."""
    if create:
        raise StudyError(
            f"storage {spec}: journal file {p} is gzipped and opens for reading only; to add trials, "
            f"unpack it (gunzip -k {p}) and use journal:{str(p)[: -len('.gz')]}"
        )
    from ._journal import unpacked_journal

    try:
        return unpacked_journal(p)
    except OSError as e:
        raise StudyError(f"storage {spec}: cannot unpack journal file {p}: {e}") from None


def _postgres_driver(url: str) -> str:
    """``postgresql://`` with the driver that is installed (SQLAlchemy 2.1 assumes psycopg 3)."""
    import importlib.util

    scheme, sep, rest = url.partition("://")
    if scheme not in ("postgresql", "postgres"):
        return url
    for module, name in (("psycopg", "psycopg"), ("psycopg2", "psycopg2")):
        if importlib.util.find_spec(module) is not None:
            return f"postgresql+{name}{sep}{rest}"
    raise StudyError("storage postgresql:// needs a driver: pip install psycopg2-binary (or psycopg[binary])")


@names_storage
def open_study(
    study_name: str,
    storage: str | None = None,
    *,
    sampler: Any = None,
    create: bool = False,
    **storage_kwargs: Any,
) -> Any:
    """Load an existing study (or create it with ``create=True``).

    Parameters
    ----------
    study_name : str
        Study name.
    storage : str, optional
        Storage in the forms of :func:`resolve_storage`.
    sampler : optuna.samplers.BaseSampler, optional
        Sampler for a study that will be optimized further.
    create : bool
        Create the study (direction maximize) when it does not exist.

    Returns
    -------
    optuna.Study
    """
    import optuna

    if create:
        with study_setup_lock(storage, study_name):  # one process at a time creates the schema and study
            st = resolve_storage(storage, study_name, create=create, **storage_kwargs)
            return optuna.create_study(
                study_name=study_name, storage=st, sampler=sampler, direction="maximize", load_if_exists=True
            )
    st = resolve_storage(storage, study_name, create=create, **storage_kwargs)
    try:
        return optuna.load_study(study_name=study_name, storage=st, sampler=sampler)
    except KeyError:
        names = [s.study_name for s in optuna.get_all_study_summaries(st)]
        raise UnknownKeyError("study", study_name, names or ["(storage holds no study)"]) from None
