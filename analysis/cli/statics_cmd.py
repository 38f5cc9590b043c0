"""``crawlergrip statics``: quasi-static metrics of a design, with optional plots.

``crawlergrip statics [--design paper|FILE] [--tension 100] [--json] [--plot FILE]``
prints every metric of :data:`tendon_model.statics.METRICS` (lengths in mm,
forces in N, labelled) and the parallel grasp force over the paper's object
widths at the given tension. ``--tension`` replaces the design's ``T_max``
(the metrics are defined at ``T_max``); it must lie in
``(0, TENSION_FACTOR_MAX * T_max]`` = (0 N, 1000 N] for the paper's 100 N: far
beyond that the quasi-static model of a printed hand means nothing. ``--plot FILE`` draws the free-closing
path, the force-width curve and the mode diagram (matplotlib). It also prints whether the
crawler can draw each of the paper's boxes up to a PP (:func:`tendon_model.statics.box_reach`).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import textwrap
from typing import Any

import numpy as np

from analysis.cli import add_design_argument, check_figure_file, describe
from analysis.facts import statics_report
from analysis.plotting.statics import statics_overview
from tendon_model.design import named_design
from tendon_model.statics import (
    METRIC_WIDTHS,
    METRICS,
    STOPPER_CONTACT_FRACTION,
)

__all__ = ["register"]

_MM = {"m"}


def _display(name: str, value: Any) -> tuple[str, str]:
    """Value and unit as printed: metres shown in mm."""
    unit = METRICS[name][0]
    if isinstance(value, (bool, np.bool_)):
        return ("yes" if value else "no"), ""
    v = float(value)
    if unit in _MM:
        v, unit = v * 1e3, "mm"
    if unit == "1":
        unit = ""
    if math.isinf(v):
        return ("inf" if v > 0 else "-inf"), unit
    return f"{v:.4g}", unit


#: Width of the printed table, characters.
LINE_WIDTH = 100


def plain_description(name: str) -> str:
    """A metric's description as the table prints it: its main clause, no internal constant names.

    The first clause of :data:`tendon_model.statics.METRICS` ``[name][1]`` (up to a semicolon,
    without asides in parentheses), with ``METRIC_WIDTHS`` written out as the widths in mm and
    ``STOPPER_CONTACT_FRACTION`` as its value; ``--json`` keeps the full text.

    Parameters
    ----------
    name : str
        A metric name.

    Returns
    -------
    str
    """
    text = METRICS[name][1]
    text = text.split("; ", 1)[0]
    while re.search(r" \([^()]*\)", text):  # asides in parentheses, innermost first
        text = re.sub(r" \([^()]*\)", "", text)
    widths = ", ".join(f"{1e3 * w:g}" for w in METRIC_WIDTHS)
    text = text.replace("METRIC_WIDTHS", f"the widths {widths} mm")
    return text.replace(
        "STOPPER_CONTACT_FRACTION of the DP", f"{STOPPER_CONTACT_FRACTION:g} of the DP length"
    )


def _run(args: argparse.Namespace) -> int:
    if args.plot:
        check_figure_file(args.plot, "--plot")  # before seconds of statics, not after
    design = named_design(args.design)
    rep = statics_report(design, args.tension)
    if args.plot:
        statics_overview(
            design if args.tension is None else design.replace(T_max=float(args.tension)), args.plot
        )
    if args.plot:
        print(f"plot written to {args.plot}", file=sys.stderr)
    if args.json:
        print(json.dumps(rep, indent=2))
        return 0
    print(
        f"quasi-static metrics of design {args.design!r} at T_max = {rep['T_max_N']:g} N "
        "(free crawler unless stated)"
    )
    w = max(26, *(len(n) for n in rep["metrics"]))
    lead = 2 + w + 1 + 10 + 1 + 3 + 1
    for name, d in rep["metrics"].items():
        v = d["value"]
        val, unit = _display(name, float(v) if isinstance(v, str) else v)
        lines = textwrap.wrap(plain_description(name), max(40, LINE_WIDTH - lead))
        print(f"  {name:<{w}} {val:>10} {unit:<3} {lines[0] if lines else ''}")
        for more in lines[1:]:
            print(" " * lead + more)
    print(f"parallel grasp at {rep['T_max_N']:g} N (contact at mid-DP):")
    for row in rep["parallel_grasp"]:
        print(
            f"  width {row['width_mm']:6.1f} mm   force {row['force_N']:7.2f} N   "
            f"stopper holds: {'yes' if row['stopper_holds'] else 'no'}"
        )
    print(
        f"draw-in reach at {rep['T_max_N']:g} N (box flat in the centred parallel pinch; "
        "necessary for a power grasp):"
    )
    for row in rep["box_reach"]:
        why = (
            "yes"
            if row["reachable"]
            else "no, "
            + (
                "belt slips"
                if not row["transmittable"]
                else "no lateral balance"
                if not row["balanced"]
                else "travel too short"
            )
        )
        print(
            f"  {row['box']:<11} needs {row['rise_needed_mm']:5.1f} mm to reach {row['touches'] or '-':<4}  "
            f"crawler travel {row['travel_mm']:5.1f} mm   reachable: {why}"
        )
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``statics`` subcommand."""
    p = subparsers.add_parser(
        "statics",
        help="quasi-static metrics of a design (grasp force, modes, ...)",
        description=describe(__doc__),
    )
    add_design_argument(p)
    p.add_argument(
        "--tension",
        type=float,
        default=None,
        help="maximum motor tension T_max in N, in (0, 10 x the design's T_max] "
        "(default: the design's, 100 N)",
    )
    p.add_argument("--json", action="store_true", help="print JSON (SI values) instead of a table")
    p.add_argument(
        "--plot",
        metavar="FILE",
        default=None,
        help="draw closing path, force-width curve and mode diagram to FILE (.png/.pdf/.svg)",
    )
    p.set_defaults(func=_run)
