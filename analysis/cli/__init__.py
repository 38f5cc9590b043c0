"""The ``crawlergrip`` command line.

Each subcommand lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (called with
the parsed arguments, returning an exit code). Errors of bad input print one
line and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from tendon_model.errors import CrawlergripError

__all__ = ["main", "build_parser"]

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
)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog="crawlergrip",
        description="Design, simulate, score and optimize the crawler gripper (Ko, RA-L 2020).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        try:
            mod = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as e:
            if e.name == f"{__name__}.{name}":
                continue  # subcommand not written yet
            raise
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("crawlergrip: interrupted; finished work was kept", file=sys.stderr)
        return 130
    except (CrawlergripError, FileNotFoundError, ValueError) as e:
        print(f"crawlergrip: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
