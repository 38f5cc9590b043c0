"""Output paths checked before a command starts its work.

:func:`check_output_file` and :func:`check_output_dir` let a command refuse an
unusable output path (missing or read-only folder, a folder where a file is
needed, a suffix the writer does not produce) before it spends minutes
computing, with one readable line naming the option.
"""

from __future__ import annotations

import os
from pathlib import Path

from tendon_model.errors import CrawlergripError

__all__ = ["check_output_dir", "check_output_file", "check_not_an_input"]


def _same_file(a: Path, b: Path) -> bool:
    """Whether two paths name one file (the same inode when both exist, else the same resolved path)."""
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
        return a.resolve() == b.resolve()
    except OSError:
        return False


def check_not_an_input(path: str | Path, what: str, inputs: dict[str, object]) -> None:
    """Refuse an output that is one of the command's own input files (it would overwrite it).

    Parameters
    ----------
    path : str or Path
        The output file.
    what : str
        The option that names it (``"--out"``).
    inputs : dict
        Option -> value of the command's input files (values that are not
        paths of existing files, e.g. ``paper``, are skipped).

    Raises
    ------
    CrawlergripError
        Naming both options and the file.
    """
    p = Path(path)
    for flag, value in inputs.items():
        if value is None or not str(value) or not Path(str(value)).is_file():
            continue
        if _same_file(p, Path(str(value))):
            raise CrawlergripError(
                f"{what} {p} is the file given as {flag}; writing it would overwrite the input: "
                "give another file name"
            )


def _writable_dir(d: Path, what: str) -> None:
    if not d.exists():
        raise CrawlergripError(f"{what}: folder {d} does not exist")
    if not d.is_dir():
        raise CrawlergripError(f"{what}: {d} is not a folder")
    if not os.access(d, os.W_OK | os.X_OK):
        raise CrawlergripError(f"{what}: folder {d} is not writable")


def check_output_file(
    path: str | Path,
    what: str = "output file",
    suffixes: tuple[str, ...] | None = None,
    inputs: dict[str, object] | None = None,
) -> Path:
    """Check that a file can be written at ``path``, without creating it.

    Parameters
    ----------
    path : str or Path
        The file to be written later.
    what : str
        How the path is named in the error (e.g. ``"--out"``).
    suffixes : tuple of str, optional
        The suffixes the writer produces (e.g. ``(".png", ".pdf", ".svg")``);
        any other suffix, or none, is refused (in any case: ``.PNG`` is ``.png``). Default: any.
    inputs : dict, optional
        Option -> input file of the command; an output that is one of them is
        refused (:func:`check_not_an_input`).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    CrawlergripError
        ``path`` is an existing folder, an existing read-only file, its
        folder is missing or not writable, or its suffix is not one of
        ``suffixes`` (one readable line).
    """
    p = Path(path)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise CrawlergripError(
            f"{what} {p}: writes {', '.join(suffixes)} files, not "
            f"{repr(p.suffix) if p.suffix else 'a file without suffix'}"
        )
    if p.is_dir():
        raise CrawlergripError(f"{what}: {p} is a folder; give a file name")
    if p.exists() and not os.access(p, os.W_OK):
        raise CrawlergripError(f"{what}: file {p} is not writable")
    _writable_dir(p.parent if str(p.parent) else Path("."), what)
    if inputs:
        check_not_an_input(p, what, inputs)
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
