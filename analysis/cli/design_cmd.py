"""``crawlergrip design``: show a design with its derived quantities, or check a design file.

``crawlergrip design show [--design paper|FILE] [--json]`` prints the design
in the mm convention, whether it lies in the paper's design space, and the
quantities that follow from it (moment arms, mode-switch tensions, initial
aperture). ``crawlergrip design check FILE|--design paper|FILE [--json]``
validates a design the way every other command reads ``--design`` (a built-in
name or a file, :func:`tendon_model.design.named_design`): exit 0 with
``ok: ...`` (or a JSON record), or exit 2 with one line naming the problem.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from analysis.cli import describe
from analysis.facts import derived_quantities
from tendon_model.design import DESIGN_SPACE, named_design
from tendon_model.errors import CrawlergripError

__all__ = ["register"]


def _show(args: argparse.Namespace) -> int:
    if args.file is not None:
        if args.design != "paper":
            raise CrawlergripError("design show takes one design: FILE or --design NAME|FILE")
        args.design = args.file
    design = named_design(args.design)
    violations = DESIGN_SPACE.violations(design)
    derived = derived_quantities(design)
    if args.json:
        print(
            json.dumps(
                {
                    "source": str(args.design),
                    "design_mm": design.to_mm(),
                    "in_design_space": not violations,
                    "violations": violations,
                    "derived": derived,
                },
                indent=2,
            )
        )
        return 0
    print(f"design: {args.design}   (lengths mm, k_s and K N/mm, forces N, angles rad)")
    width = max(len(k) for k in design.to_mm())
    for k, v in design.to_mm().items():
        vs = f"{v:.6g}" if isinstance(v, float) else str(v)
        print(f"  {k:<{width}}  {vs}")
    if violations:
        print("inside the paper's design space (Table I): no; " + "; ".join(violations))
    else:
        print("inside the paper's design space (Table I): yes")
    print("derived:")
    for k, d in derived.items():
        print(f"  {k:<16} {np.round(d['value'], 4):>10g} {d['unit']:<4}  {d['label']}")
    return 0


def _check(args: argparse.Namespace) -> int:
    if (args.file is None) == (args.design is None):
        raise CrawlergripError("design check takes one design: FILE or --design NAME|FILE")
    args.file = args.file if args.file is not None else args.design
    design = named_design(args.file)
    violations = DESIGN_SPACE.violations(design)
    if args.json:
        body = {
            "file": str(args.file),
            "valid": True,
            "in_design_space": not violations,
            "violations": violations,
            "design_mm": design.to_mm(),
        }
        print(json.dumps(body, indent=2))
        return 0
    if violations:
        where = "outside the paper's design space (Table I): " + "; ".join(violations)
    else:
        where = "inside the paper's design space (Table I)"
    print(f"ok: {args.file} is a valid design, {where}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``design`` subcommand and its ``show`` and ``check`` actions."""
    p = subparsers.add_parser("design", help="show or check a gripper design", description=describe(__doc__))
    sub = p.add_subparsers(dest="design_command", metavar="ACTION")
    sub.required = True
    show = sub.add_parser("show", help="print a design, its design-space status and derived quantities")
    show.add_argument(
        "--design",
        default="paper",
        metavar="paper|FILE",
        help="'paper' or a .toml/.json design file (default: paper)",
    )
    show.add_argument("file", nargs="?", help="a design file (the same as --design FILE)")
    show.add_argument("--json", action="store_true", help="print JSON instead of a table")
    show.set_defaults(func=_show)
    check = sub.add_parser("check", help="validate a design ('paper' or a design file)")
    check.add_argument("file", nargs="?", help="a .toml or .json design file (or 'paper')")
    check.add_argument(
        "--design",
        metavar="paper|FILE",
        help="the same, as every other command takes it: 'paper' or a design file",
    )
    check.add_argument(
        "--json",
        action="store_true",
        help="print JSON (file, valid, in_design_space, violations, design_mm) instead of a line",
    )
    check.set_defaults(func=_check)
