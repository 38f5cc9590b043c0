"""The ``crawlergrip`` command line.

Each subcommand lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (called with
the parsed arguments, returning an exit code). Errors of bad input
(:class:`~tendon_model.errors.CrawlergripError`, ``ValueError``) and of the
file system (any ``OSError``: a missing file or folder, a folder where a file
is needed, no permission, a full disk) print one line ``crawlergrip: error:
...`` and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from pathlib import Path
from typing import Any

from tendon_model.errors import CrawlergripError, CrawlergripWarning, UnknownKeyError

__all__ = [
    "main",
    "build_parser",
    "describe",
    "add_design_argument",
    "add_workers_argument",
    "choices_metavar",
    "resolve_workers",
    "check_figure_file",
    "suggest",
    "version",
]

# Order is the order of `crawlergrip --help`.
COMMAND_MODULES = (
    "design_cmd",
    "statics_cmd",
    "simulate_cmd",
    "score_cmd",
    "screen_cmd",
    "sensitivity_cmd",
    "optimize_cmd",
    "study_cmd",
    "report_cmd",
    "calibrate_cmd",
    "export_cmd",
)


def version() -> str:
    """The installed crawlergrip version (from the package metadata; ``"unknown"`` when not installed)."""
    import importlib.metadata as md

    try:
        return md.version("crawlergrip")
    except md.PackageNotFoundError:
        return "unknown"


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The top-level parser with every subcommand, or with only ``command``'s.

    Parameters
    ----------
    command : str, optional
        A subcommand name (``"simulate"``): only its module is imported, so a
        command does not pay for the imports of the others (sympy, SciPy,
        Optuna, matplotlib). Default: all of them (for ``--help``).
    """
    parser = argparse.ArgumentParser(
        prog="crawlergrip",
        description="Design, simulate, score and optimize the crawler gripper (Ko, RA-L 2020).",
    )
    parser.add_argument("--version", action="version", version=f"crawlergrip {version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    names = [f"{command}_cmd"] if f"{command}_cmd" in COMMAND_MODULES else COMMAND_MODULES
    for name in names:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (130 after Ctrl-C, at any moment)."""
    try:
        return _main(argv)
    except KeyboardInterrupt:  # during the imports or the parsing, before a command runs
        print("crawlergrip: interrupted", file=sys.stderr)
        return 130


def _main(argv: list[str] | None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    _tolerant_streams()
    parser = build_parser(argv[0] if argv and not argv[0].startswith("-") else None)
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        # crawlergrip's own warnings are messages to the user (what was repaired), printed as
        # one line, even where the interpreter turns other warnings into errors (-W error).
        warnings.simplefilter("default", CrawlergripWarning)
        warnings.showwarning = _one_line_warning(warnings.showwarning)
        return _run(args)


def _tolerant_streams() -> None:
    """Print what the terminal's encoding cannot show as escapes (a file named with an emoji under
    ``PYTHONIOENCODING=ascii``), instead of failing on it."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError):  # replaced (tests) or closed
            pass


def _one_line(e: BaseException) -> str:
    """An error's message on one line: a newline (e.g. in a file name) is shown as ``\\n``."""
    return str(e).replace("\r", "\\r").replace("\n", "\\n")


def _one_line_warning(previous):
    """A ``warnings.showwarning`` that prints crawlergrip's own warnings as one line on stderr."""

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, CrawlergripWarning):
            print(f"crawlergrip: warning: {message}", file=sys.stderr)
        else:
            previous(message, category, filename, lineno, file, line)

    return show


def _check_environment() -> None:
    """Refuse a ``CRAWLERGRIP_JIT`` that is neither on nor off before any work (planar_sim.jit)."""
    import os

    if os.environ.get("CRAWLERGRIP_JIT") is not None:
        from planar_sim.jit import env_setting

        env_setting()


def _run(args: argparse.Namespace) -> int:
    try:
        _check_environment()
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("crawlergrip: interrupted; finished work was kept", file=sys.stderr)
        return 130
    except UnknownKeyError as e:
        hint = suggest(e.key, e.valid)
        text = _one_line(e) + (f"; did you mean {hint}?" if hint else "")
        print(f"crawlergrip: error: {text}", file=sys.stderr)
        return 2
    except (CrawlergripError, ValueError) as e:
        print(f"crawlergrip: error: {_one_line(e)}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): stop quietly
        _silence_stdout()
        return 141
    except OSError as e:
        print(f"crawlergrip: error: {_os_message(e)}", file=sys.stderr)
        return 2


def suggest(key: object, valid: tuple[str, ...] | list[str]) -> str | None:
    """The valid name the user most likely meant, or None.

    A name equal up to case wins (``l_d`` -> ``l_D``); otherwise the closest by
    :func:`difflib.get_close_matches` (ratio >= 0.6).

    Parameters
    ----------
    key : object
        The unknown name as given.
    valid : sequence of str
        The names that would have been accepted.

    Returns
    -------
    str or None
    """
    import difflib

    text = str(key)
    valid = [str(v) for v in valid]
    same_case = [v for v in valid if v.lower() == text.lower()]
    if same_case:
        return same_case[0]
    close = difflib.get_close_matches(text, valid, n=1, cutoff=0.6)
    return close[0] if close else None


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the flush at exit does not fail on a closed pipe again."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout replaced (tests) or already closed
        pass


def _os_message(e: OSError) -> str:
    """One line for a file-system error: what went wrong and on which path."""
    what = e.strerror or str(e) or type(e).__name__
    if e.filename is not None and e.filename2 is not None:
        return _one_line(f"{what}: {e.filename} -> {e.filename2}")
    if e.filename is not None:
        return _one_line(f"{what}: {e.filename}")
    return _one_line(what.strip()) if what.strip() else type(e).__name__


def add_design_argument(parser: argparse.ArgumentParser, what: str = "the design") -> None:
    """Add ``--design`` (default ``paper``): a named design or a design file, read by ``named_design``."""
    parser.add_argument(
        "--design",
        default="paper",
        metavar="paper|FILE",
        help=f"{what}: 'paper' or a design file (.toml/.json, mm convention); default paper",
    )


def add_engine_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--engine {pymunk,mujoco}`` (default pymunk): the physics beneath the trials."""
    parser.add_argument(
        "--engine",
        default="pymunk",
        metavar="{pymunk,mujoco}",
        help="physics engine of the trials: pymunk (default) or mujoco (needs the mujoco extra); "
        "the same trial protocol and rules in both",
    )


def resolve_engine(name: str) -> Any:
    """The engine settings for ``--engine NAME``; an unknown name or a missing package is one line.

    Returns
    -------
    planar_sim.engine.EngineSettings
    """
    from planar_sim.engine import engine_settings

    return engine_settings(name).check_available()


def choices_metavar(choices: tuple[str, ...] | list[str]) -> str:
    """``{a,b,c}``: the metavar that lists a flag's choices in ``--help``.

    The command checks the value itself (one readable line naming the valid ones), so argparse's
    ``choices=`` with its usage dump is not used.
    """
    return "{" + ",".join(choices) + "}"


def add_workers_argument(parser: argparse.ArgumentParser, what: str = "worker processes") -> None:
    """Add ``--workers N``; the default (None) is every core of this machine, see :func:`resolve_workers`."""
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help=f"{what} (default: all cores of this machine; at most 4 per core)",
    )


def resolve_workers(workers: int | None, tasks: int | None = None) -> int:
    """The number of worker processes a command uses.

    Parameters
    ----------
    workers : int or None
        ``--workers`` as given; None means every core of this machine.
    tasks : int, optional
        Independent pieces of work; the default is capped at it (no processes started for nothing).

    Returns
    -------
    int
        ``min(workers, tasks)`` when given, else ``min(cores, tasks)``, at least 1: no process is
        started without a task.

    Raises
    ------
    ArgumentError
        ``workers`` is not an integer in [1, 4 per core] (:func:`analysis._util.check_workers`).
    """
    from analysis._util import check_workers
    from analysis.batch import default_workers

    n = default_workers() if workers is None else check_workers(workers, "--workers")
    return max(1, min(n, tasks) if tasks is not None else n)


def check_figure_file(path: str, flag: str) -> None:
    """Refuse a figure output before any work: a missing or read-only folder, or an unknown format.

    Parameters
    ----------
    path : str
        The image file to be written (``.png``, ``.pdf``, ``.svg``, ...).
    flag : str
        The option that named it (e.g. ``"--plot"``), for the message.
    """
    from matplotlib.backend_bases import FigureCanvasBase

    from analysis.cli._output import check_output_file

    kinds = tuple(f".{k}" for k in FigureCanvasBase.get_supported_filetypes())
    check_output_file(path, flag)
    suffix = Path(path).suffix.lower()
    if suffix not in kinds:
        raise CrawlergripError(
            f"{flag} {path}: unknown image format {suffix or '(no suffix)'!r}; use .png, .pdf or .svg"
        )


def describe(doc: str | None) -> str:
    """A subcommand's ``--help`` description from its module docstring.

    The first line of ``doc`` with the reST double backquotes removed, so that
    a docstring starting with the command in literal markup reads
    ``crawlergrip score: simulate ...`` in ``--help``.
    """
    first = (doc or "").strip().splitlines()[0] if (doc or "").strip() else ""
    return first.replace("``", "")


if __name__ == "__main__":
    sys.exit(main())
