"""The report's sections: each builder computes with the public APIs and fills a :class:`Section`.

A builder is ``build_<key>(ctx, sec)``. It calls the packages' public
functions (never their internals), turns the numbers into figures with
:mod:`analysis.plotting`, and writes captions that say what to read
from each figure. Every part that depends on an API runs inside
``sec.attempt(...)``: if the API is missing or raises, the report still builds
and shows a note in that place.

Units: SI in the computations; mm, N, N mm and degrees in tables and axes.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable

from ..document import Section
from ..friction import build_friction
from ._context import ReportContext
from .grasp import build_ejection, build_sensitivity
from .model import build_closing, build_grasp_force, build_modes, build_parameters, build_transmission
from .prototype import build_prototype
from .study import build_conclusions, build_study, build_summary
from .trials import build_trials

__all__ = [
    "CONCLUSIONS",
    "SECTIONS",
    "SUMMARY",
    "ReportContext",
    "build_closing",
    "build_conclusions",
    "build_ejection",
    "build_grasp_force",
    "build_modes",
    "build_parameters",
    "build_prototype",
    "build_sections",
    "build_sensitivity",
    "build_study",
    "build_summary",
    "build_transmission",
    "build_trials",
]


#: (key, title, builder) in display order.
SECTIONS: tuple[tuple[str, str, Callable[[ReportContext, Section], None]], ...] = (
    ("parameters", "Design parameters", build_parameters),
    ("transmission", "Tendon transmission: moment arms", build_transmission),
    ("modes", "Slider modes against motor tension", build_modes),
    ("closing", "Free closing", build_closing),
    ("grasp-force", "Parallel grasp force", build_grasp_force),
    ("friction", "Transmission friction", build_friction),
    ("ejection", "Grasp states, ejection and crawler draw-in", build_ejection),
    ("sensitivity", "Sensitivity of the statics metrics", build_sensitivity),
    ("trials", "Simulated grasp trials and score", build_trials),
    ("prototype", "The prototype's experiments", build_prototype),
    ("study", "Optimization study", build_study),
)


#: The summary section, built after the others (it reads their results) and shown first.
SUMMARY: tuple[str, str, Callable[[ReportContext, Section], None]] = ("summary", "Summary", build_summary)

#: The conclusions, built after the others and shown before the summary.
CONCLUSIONS: tuple[str, str, Callable[[ReportContext, Section], None]] = (
    "conclusions",
    "Conclusions",
    build_conclusions,
)


Builder = Callable[[ReportContext, Section], None]


def _run(ctx: ReportContext, key: str, title: str, builder: Builder) -> Section:
    sec = Section(key=key, title=title)
    if ctx.on_section is not None:
        ctx.on_section(title)
    t0 = time.perf_counter()
    with sec.attempt(f"section '{title}'"), warnings.catch_warnings():
        # Metrics that are undefined somewhere (0/0, inf - inf) are shown as blanks; their numpy
        # warnings would only clutter the command line.
        warnings.simplefilter("ignore", RuntimeWarning)
        builder(ctx, sec)
    sec.seconds = time.perf_counter() - t0
    return sec


def build_sections(ctx: ReportContext) -> list[Section]:
    """Run every builder (conclusions and summary shown first); a builder that raises leaves a note."""
    out = [_run(ctx, key, title, builder) for key, title, builder in SECTIONS]
    return [_run(ctx, *CONCLUSIONS), _run(ctx, *SUMMARY), *out]
