"""Optuna journal files: an append that Ctrl-C cannot cut, and gzipped journals opened for reading.

:func:`_journal_backend` is the journal backend every study on a ``journal:PATH`` storage uses
(appends run with Ctrl-C held back, so no lock file is left behind).

The project commits its studies' Optuna journals gzipped (``studies/NAME.journal.gz``), a tenth
of their size. :func:`unpacked_journal` gives a plain copy of such a journal that Optuna can
open: it is unpacked once per process into a temporary folder, removed when the process ends.
Anything written to the study while it is open this way (the re-scoring cache of
``crawlergrip study show``) goes to that copy and is not kept; to append trials, unpack the
journal for good (``gunzip -k FILE.gz``) and open the plain file.
"""

from __future__ import annotations

import atexit
import contextlib
import gzip
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = ["is_gzipped_journal", "unpacked_journal"]

_COPIES: dict[tuple[str, int, int], Path] = {}
_FOLDER: list[Path] = []


def is_gzipped_journal(path: str | Path) -> bool:
    """Whether a journal path names a gzipped journal (its name ends in ``.gz``)."""
    return str(path).endswith(".gz")


def _folder() -> Path:
    if not _FOLDER:
        d = Path(tempfile.mkdtemp(prefix="crawlergrip-journal-"))
        atexit.register(shutil.rmtree, d, ignore_errors=True)
        _FOLDER.append(d)
    return _FOLDER[0]


def unpacked_journal(path: str | Path) -> Path:
    """A plain, temporary copy of the gzipped journal ``path``, made once per process.

    Parameters
    ----------
    path : str or Path
        An existing gzipped Optuna journal file (``*.journal.gz``).

    Returns
    -------
    Path
        The unpacked copy (in a temporary folder removed at exit). The same file, unchanged
        since, gives the same copy.

    Raises
    ------
    FileNotFoundError
        ``path`` does not exist.
    OSError
        ``path`` is not a gzip file (``gzip.BadGzipFile``) or cannot be read.
    """
    p = Path(path).resolve()
    st = p.stat()
    key = (str(p), st.st_mtime_ns, st.st_size)
    if key in _COPIES and _COPIES[key].exists():
        return _COPIES[key]
    out = _folder() / f"{len(_COPIES)}-{p.name[: -len('.gz')]}"
    part = out.with_name(out.name + ".part")
    with gzip.open(p, "rb") as src, open(part, "wb") as dst:
        shutil.copyfileobj(src, dst, 1 << 20)
    part.replace(out)  # a copy is whole or absent
    _COPIES[key] = out
    return out


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold back Ctrl-C until the block ends; then it is raised (or handled) as usual.

    Python runs signal handlers, and so raises ``KeyboardInterrupt``, only in
    the main thread: there the SIGINT handler is swapped for one that notes
    the signal for the block's duration. Another thread's block needs nothing.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    try:
        old = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    except (ValueError, OSError):  # pragma: no cover - no signals here
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        if caught:
            if callable(old):
                old(signal.SIGINT, None)  # Python's default handler raises KeyboardInterrupt
            elif old == signal.SIG_DFL:
                raise KeyboardInterrupt


def _journal_backend(path: str) -> Any:
    """Optuna's journal file backend, whose appends Ctrl-C cannot cut.

    Optuna takes a lock file (a symlink) around each append; a
    ``KeyboardInterrupt`` that lands between creating and removing it leaves
    the lock behind, and every other process on the journal then waits about
    20 s before it breaks the lock. Each append (lock, write, unlock) runs with
    Ctrl-C held back (:func:`_sigint_deferred`), and it is raised right after.
    """
    import optuna

    journal = getattr(optuna.storages, "journal", None)
    if journal is not None and hasattr(journal, "JournalFileBackend"):
        return _backend_class()(path)
    return optuna.storages.JournalFileStorage(path)  # Optuna < 4.0


_BACKEND: list[type] = []


def _backend_class() -> type:
    """The interrupt-safe subclass of Optuna's ``JournalFileBackend`` (made once; Optuna imported lazily)."""
    if not _BACKEND:
        from optuna.storages.journal import JournalFileBackend

        class InterruptSafeJournalBackend(JournalFileBackend):
            """``JournalFileBackend`` whose appends run with Ctrl-C held back (see ``_journal_backend``)."""

            def append_logs(self, logs: list[dict[str, Any]]) -> None:
                with _sigint_deferred():
                    super().append_logs(logs)

        InterruptSafeJournalBackend.__module__ = __name__
        InterruptSafeJournalBackend.__qualname__ = "InterruptSafeJournalBackend"
        _BACKEND.append(InterruptSafeJournalBackend)
    return _BACKEND[0]


def __getattr__(name: str) -> Any:  # pickle finds the class by name in a fresh process
    if name == "InterruptSafeJournalBackend":
        return _backend_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
