"""Writing result files safely: atomic replacement and output paths checked before work starts.

Every results file crawlergrip writes (designs, scores, trial results,
screening tables) goes through :func:`atomic_write_text` or
:func:`atomic_write`: the content is written to a temporary file in the
target's folder, flushed to disk and renamed over the target, so a reader
sees either the old file or the complete new one, never half of it, and an
error leaves no temporary file behind.

:func:`check_output_file` and :func:`check_output_dir` let a command refuse
an unusable output path (missing or read-only folder, a folder where a file
is needed, ...) before it spends minutes computing.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import CrawlergripError

__all__ = ["atomic_write_text", "atomic_write", "temp_beside", "check_output_file", "check_output_dir"]


def temp_beside(path: str | Path) -> Path:
    """A new, empty temporary file in ``path``'s folder (same file system, so a rename is atomic).

    Parameters
    ----------
    path : str or Path
        The file the temporary one will replace.

    Returns
    -------
    Path
        ``<folder>/.<name>.<random>.tmp``; the caller renames or removes it.
    """
    path = Path(path)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    return Path(name)


def atomic_write(path: str | Path, write: Callable[[Path], object]) -> Path:
    """Produce ``path`` by calling ``write(tmp)`` on a temporary file and renaming it over ``path``.

    Parameters
    ----------
    path : str or Path
        The file to produce. Its folder must exist.
    write : callable
        ``write(tmp_path)`` writes the whole content to ``tmp_path`` (e.g.
        ``lambda p: df.to_parquet(p)``); its return value is ignored.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        The folder is missing or not writable, or ``write`` failed; the
        temporary file is removed and an existing ``path`` is left untouched.
    """
    path = Path(path)
    tmp = temp_beside(path)
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        # mkstemp makes 0600 files: keep the replaced file's permissions, else the usual 0644.
        os.chmod(tmp, path.stat().st_mode & 0o7777 if path.exists() else 0o644)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (temporary file in the same folder, then rename).

    Parameters
    ----------
    path : str or Path
        The file to write; its folder must exist.
    text : str
        The whole content.
    encoding : str
        Text encoding.

    Returns
    -------
    Path
        ``path``.
    """
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding=encoding))


def _writable_dir(d: Path, what: str) -> None:
    if not d.exists():
        raise CrawlergripError(f"{what}: folder {d} does not exist")
    if not d.is_dir():
        raise CrawlergripError(f"{what}: {d} is not a folder")
    if not os.access(d, os.W_OK | os.X_OK):
        raise CrawlergripError(f"{what}: folder {d} is not writable")


def check_output_file(path: str | Path, what: str = "output file") -> Path:
    """Check that a file can be written at ``path``, without creating it.

    Parameters
    ----------
    path : str or Path
        The file to be written later.
    what : str
        How the path is named in the error (e.g. ``"--out"``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    CrawlergripError
        ``path`` is an existing folder, an existing read-only file, or its
        folder is missing or not writable (one readable line).
    """
    p = Path(path)
    if p.is_dir():
        raise CrawlergripError(f"{what}: {p} is a folder; give a file name")
    if p.exists() and not os.access(p, os.W_OK):
        raise CrawlergripError(f"{what}: file {p} is not writable")
    _writable_dir(p.parent if str(p.parent) else Path("."), what)
    return p


def check_output_dir(path: str | Path, what: str = "output folder") -> Path:
    """Check that ``path`` is (or can be created as) a writable folder, without creating it.

    Parameters
    ----------
    path : str or Path
        The folder to be written into later (created with its parents when missing).
    what : str
        How the path is named in the error (e.g. ``"--out"``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    CrawlergripError
        ``path`` (or one of its ancestors) is an existing file, or the nearest
        existing ancestor is not writable.
    """
    p = Path(path)
    if p.exists():
        if not p.is_dir():
            raise CrawlergripError(f"{what}: {p} exists and is a file, not a folder")
        _writable_dir(p, what)
        return p
    anc = p.parent
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise CrawlergripError(f"{what}: cannot create folder {p}: {anc} is a file")
    _writable_dir(anc, what)
    return p
