"""Writing result files safely: atomic replacement and output paths checked before work starts.

Every results file crawlergrip writes (designs, scores, trial results,
screening tables) goes through :func:`atomic_write_text` or
:func:`atomic_write`: the content is written to a temporary file in the
target's folder, flushed to disk and renamed over the target, so a reader
sees either the old file or the complete new one, never half of it, and an
error leaves no temporary file behind.

:func:`read_input_file` and :func:`parse_data_file` are the one way an input
file (a design file, a list of designs) is read: the suffix, the file type
(regular file) and the size are checked before a byte is read, and every way
parsing can fail becomes one :class:`~tendon_model.errors.InputFileError`.
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
import tomllib
from collections.abc import Callable
from pathlib import Path

from .errors import InputFileError, UnknownKeyError

__all__ = [
    "atomic_write_text",
    "atomic_write",
    "temp_beside",
    "read_input_file",
    "parse_data_file",
    "MAX_INPUT_BYTES",
]

#: Largest input file read (design files, warm-start lists), bytes: 1 MB.
MAX_INPUT_BYTES: int = 1_000_000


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
        The folder is missing or not writable, or ``write`` failed (the error
        names ``path``); the temporary file is removed and an existing
        ``path`` is left untouched.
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
    except OSError as e:
        tmp.unlink(missing_ok=True)
        if e.filename is None or str(e.filename) == str(tmp):
            # A failed write ("File too large", "No space left on device") names no file, or the
            # temporary one: name the file that was being written.
            raise OSError(e.errno, e.strerror or str(e), str(path)) from None
        raise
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


def read_input_file(
    path: str | Path, what: str, suffixes: tuple[str, ...], max_bytes: int = MAX_INPUT_BYTES
) -> bytes:
    """The bytes of a small input file, checked before they are read.

    The order matters: the suffix first, then the file type and size from
    the open file descriptor (opened without blocking, so a FIFO or a device
    named ``x.json`` is refused instead of blocking or being read whole), and
    at most ``max_bytes + 1`` bytes are ever read.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        How the file is named in errors (e.g. ``"design file"``).
    suffixes : tuple of str
        Accepted suffixes, e.g. ``(".toml", ".json")``.
    max_bytes : int
        Largest accepted size, bytes (default 1 MB).

    Returns
    -------
    bytes
        The whole content.

    Raises
    ------
    UnknownKeyError
        The suffix is not one of ``suffixes``.
    FileNotFoundError
        The file does not exist.
    InputFileError
        Not a regular file, larger than ``max_bytes``, or unreadable.
    """
    p = Path(path)
    if p.suffix.lower() not in suffixes:  # d.TOML is a TOML file (as the writers take it)
        raise UnknownKeyError(f"{what} suffix", p.suffix, list(suffixes))
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} not found: {p}") from None
    except IsADirectoryError:
        raise InputFileError(what, p, "must be a file, not a folder") from None
    except OSError as e:
        raise InputFileError(what, p, f"cannot be opened: {e.strerror or type(e).__name__}") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise InputFileError(what, p, "must be a file, not a folder")
        if not stat.S_ISREG(st.st_mode):
            raise InputFileError(what, p, "must be a regular file, not a device, FIFO or socket")
        if st.st_size > max_bytes:
            raise InputFileError(what, p, f"must be at most {max_bytes} bytes, not {st.st_size}")
        chunks, n = [], 0
        while n <= max_bytes:
            b = os.read(fd, max_bytes + 1 - n)
            if not b:
                break
            chunks.append(b)
            n += len(b)
        if n > max_bytes:  # grew while being read
            raise InputFileError(what, p, f"must be at most {max_bytes} bytes (it grew while read)")
        return b"".join(chunks)
    except OSError as e:
        raise InputFileError(what, p, f"cannot be read: {e.strerror or type(e).__name__}") from None
    finally:
        os.close(fd)


class _DuplicateKey(ValueError):
    def __init__(self, key: str):
        super().__init__(key)
        self.key = key


def _unique_keys(pairs: list[tuple[str, object]]) -> dict[str, object]:
    """``object_pairs_hook`` of :func:`json.loads`: a JSON object as a dict, refusing a repeated key."""
    out: dict[str, object] = {}
    for k, v in pairs:
        if k in out:
            raise _DuplicateKey(k)
        out[k] = v
    return out


def parse_data_file(raw: bytes, path: str | Path, what: str) -> object:
    """Parse the bytes of a ``.json`` or ``.toml`` file (by ``path``'s suffix) into Python values.

    Parameters
    ----------
    raw : bytes
        The file's content (see :func:`read_input_file`).
    path : str or Path
        The file, for its suffix and for error messages.
    what : str
        How the file is named in errors.

    Returns
    -------
    object
        The parsed document (a dict for TOML; any JSON value for JSON).

    Raises
    ------
    InputFileError
        Not UTF-8, not valid JSON/TOML, a key repeated in one table (JSON
        would keep the last silently; TOML refuses it), nested too deeply, or
        an integer with too many digits; one line naming the file.
    """
    p = Path(path)
    try:
        text = raw.decode("utf-8-sig")  # a byte-order mark (a file saved by some editors) is skipped
    except UnicodeDecodeError as e:
        raise InputFileError(what, p, f"must be UTF-8 text (invalid byte at offset {e.start})") from None
    kind = "JSON" if p.suffix.lower() == ".json" else "TOML"
    try:
        return json.loads(text, object_pairs_hook=_unique_keys) if kind == "JSON" else tomllib.loads(text)
    except _DuplicateKey as e:  # TOML refuses a repeated key itself; JSON would keep the last one
        raise InputFileError(what, p, f"must not repeat a key ({e.key!r} twice in one table)") from None
    except json.JSONDecodeError as e:
        raise InputFileError(
            what, p, f"must be valid JSON ({e.msg}: line {e.lineno}, column {e.colno})"
        ) from None
    except tomllib.TOMLDecodeError as e:
        raise InputFileError(what, p, f"must be valid TOML ({e})") from None
    except RecursionError:
        raise InputFileError(what, p, f"must be valid {kind} (nested too deeply to parse)") from None
    except (ValueError, OverflowError, MemoryError) as e:  # e.g. an integer of more than 4300 digits
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise InputFileError(what, p, f"must be valid {kind} ({first})") from None
