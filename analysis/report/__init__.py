"""Design reports: one self-contained HTML file and the same content as a PDF.

:func:`build_report` computes every section for one design (statics,
sensitivities, simulated trials, and optionally an optimization study),
then writes ``report.html`` (CSS inline, figures as base64 PNG, no external
reference of any kind, so it opens offline) and ``report.pdf`` (A4 pages,
drawn with matplotlib alone). Both are written to temporary names and
renamed only when both are complete, so a failed build never leaves a
half-written report.

Sections whose backing API is missing or raises still appear, with a visible
note saying what could not be built; :attr:`ReportPaths.sections` lists each
section's status.

Examples
--------
>>> from tendon_model import named_design
>>> from analysis.report import build_report
>>> paths = build_report(named_design("paper"), "report/", quick=True)  # doctest: +SKIP
>>> paths.html  # doctest: +SKIP
PosixPath('report/report.html')
"""

from __future__ import annotations

import datetime as _dt
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from planar_sim.engine import engine_settings
from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError

from .._util import check_int, check_workers, versions
from .document import FigureItem, Report, Section, Table
from .html import render_html
from .pdf import write_pdf
from .sections import SECTIONS, ReportContext, build_sections

__all__ = [
    "build_report",
    "ReportPaths",
    "Report",
    "Section",
    "FigureItem",
    "Table",
    "SECTIONS",
    "REPORT_STEM",
]

#: File stem of the written report: ``<out_dir>/report.html`` and ``report.pdf``.
REPORT_STEM = "report"


@dataclass(frozen=True)
class ReportPaths:
    """Where a report was written and how its build went.

    Attributes
    ----------
    html : pathlib.Path
        The self-contained HTML file.
    pdf : pathlib.Path
        The PDF with the same content.
    seconds : float
        Wall time of the whole build, s.
    sections : dict of str to str
        Section key -> ``"ok"``, ``"degraded"`` or ``"skipped"``.
    section_seconds : dict of str to float
        Section key -> build time, s.
    notes : dict of str to list of str
        Section key -> the visible notes of that section.
    """

    html: Path
    pdf: Path
    seconds: float
    sections: dict[str, str] = field(default_factory=dict)
    section_seconds: dict[str, float] = field(default_factory=dict)
    notes: dict[str, list[str]] = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        """True when no section is degraded (skipped sections, e.g. no study, are fine)."""
        return all(s != "degraded" for s in self.sections.values())


def build_report(
    design: GripperDesign,
    out_dir: str | Path,
    study: str | None = None,
    storage: str | None = None,
    trials: int = 4,
    seed: int = 0,
    quick: bool = False,
    label: str | None = None,
    workers: int | None = None,
    progress: bool | None = False,
    measurements: str | Path | None = None,
    engine: Any = None,
) -> ReportPaths:
    """Build the design report and write it as HTML and PDF.

    Parameters
    ----------
    design : GripperDesign
        The design to report on (SI).
    out_dir : str or pathlib.Path
        Directory to write ``report.html`` and ``report.pdf`` into (created if missing).
    study : str, optional
        Name of an Optuna study whose history and parameter importances to include.
    storage : str, optional
        Optuna storage URL of ``study`` (e.g. ``sqlite:///studies.db``); required with ``study``.
    trials : int
        Simulated trials per object (the paper's m = 4); ``quick`` lowers it to 1.
    seed : int
        Base seed of the simulated trials and the sensitivity samples (>= 0). The report
        is the same for the same seed, on one machine.
    quick : bool
        Smaller sensitivity samples and one trial per object, for a fast look.
    label : str, optional
        Name shown for the design (default ``"paper"`` for the paper's optimum, else ``"design"``;
        the CLI passes ``paper``, the file name or the study).
    workers : int, optional
        Processes for the simulated trials; default ``min(2, cpu count)``; 1 runs them in this process.
    progress : bool or None
        A bar over the sections (and the writing of the files) on stderr: True always, False never,
        None only when stderr is a terminal (:mod:`analysis.progress`).
    measurements : str or pathlib.Path, optional
        Measurements taken on a prototype (the CSV of ``crawlergrip calibrate``), shown against
        the model with and without friction; read before anything is built.
    engine : str or planar_sim.engine.EngineSettings, optional
        The physics engine of the simulated trials (default Pymunk). With MuJoCo installed the
        report also scores the design in the other engine, side by side per object.

    Returns
    -------
    ReportPaths
        Paths of the two files, build time and per-section status.

    Raises
    ------
    TypeError
        When ``design`` is not a GripperDesign.
    ArgumentError
        When ``trials`` < 1, ``seed`` < 0, ``workers`` < 1, or ``study`` is given
        without ``storage``.
    """
    if not isinstance(design, GripperDesign):
        raise TypeError(f"design must be a GripperDesign, got {type(design).__name__}")
    check_int("trials", trials, 1)
    check_int("seed", seed, 0)
    if study is not None and not storage:
        raise ArgumentError("storage", storage, "is required when a study is given (an Optuna storage URL)")
    check_workers(workers)
    if measurements is not None:
        from analysis.calibrate import read_measurements

        read_measurements(measurements)  # a bad file fails here, before minutes of work
        measurements = str(measurements)
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n_trials = 1 if quick else trials
    label = label or ("paper" if design == GripperDesign.paper_optimum() else "design")
    n_workers = workers if workers is not None else max(1, min(2, os.cpu_count() or 1))

    from analysis.progress import progress_bar

    bar = progress_bar(len(SECTIONS) + 3, "report", progress, unit="step")
    started: list[str] = []

    def on_section(title: str) -> None:
        if started:
            bar.update(1)
        started.append(title)
        bar.set_postfix_str(title, refresh=True)

    from analysis.batch import make_pool

    executor = make_pool(n_workers) if n_workers > 1 else None  # workers die with this process
    try:
        ctx = ReportContext(
            on_section=on_section,
            design=design,
            label=label,
            study=study,
            storage=storage,
            trials=n_trials,
            seed=seed,
            quick=quick,
            executor=executor,
            measurements=measurements,
            engine=engine_settings(engine),
        )
        sections = build_sections(ctx)
    except BaseException:
        bar.close()
        raise
    finally:
        if executor is not None:
            executor.shutdown(wait=True, cancel_futures=True)

    bar.update(1)
    bar.set_postfix_str("writing HTML and PDF", refresh=True)
    v = {k: x for k, x in versions("matplotlib", "optuna").items() if x != "not installed"}
    facts = [
        ("generated", _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")),
        ("design", label),
        ("trials per object", str(n_trials)),
        ("base seed", str(seed)),
        ("mode", "quick" if quick else "full"),
        ("physics engine", engine_settings(engine).name),
    ]
    facts += sorted(ctx.facts.items())
    facts += [(f"{k}", val) for k, val in v.items() if f"{k} version" not in ctx.facts]
    report = Report(
        title="crawlergrip design report", subtitle=f"Design '{label}'", facts=facts, sections=sections
    )

    html_path = out / f"{REPORT_STEM}.html"
    pdf_path = out / f"{REPORT_STEM}.pdf"
    tmp_html = out / f".{REPORT_STEM}.html.{os.getpid()}.tmp"
    tmp_pdf = out / f".{REPORT_STEM}.pdf.{os.getpid()}.tmp"
    try:
        tmp_html.write_text(render_html(report), encoding="utf-8")
        write_pdf(report, tmp_pdf)
        tmp_pdf.replace(pdf_path)
        tmp_html.replace(html_path)
    finally:
        bar.close()
        for p in (tmp_html, tmp_pdf):
            if p.exists():
                p.unlink()
    return ReportPaths(
        html=html_path,
        pdf=pdf_path,
        seconds=time.perf_counter() - t0,
        sections={s.key: s.status for s in sections},
        section_seconds={s.key: s.seconds for s in sections},
        notes={s.key: list(s.notes) for s in sections if s.notes},
    )
