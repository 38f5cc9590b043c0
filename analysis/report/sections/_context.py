"""The report's shared state (:class:`ReportContext`) and small helpers of the section builders."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tendon_model.design import MM_FIELDS, N_PER_MM_FIELDS, GripperDesign

from ..findings import build_findings


@dataclass
class ReportContext:
    """Inputs and shared, cached results of one report build.

    Attributes
    ----------
    design : GripperDesign
        The design reported on.
    label : str
        How the design was named (``"paper"`` or a file name).
    study, storage : str or None
        Optuna study name and storage URL, when the report covers a study.
    trials : int
        Simulated trials per object.
    seed : int
        Base seed of the trials and of the sensitivity samples.
    quick : bool
        Smaller samples and fewer trials, for a fast look.
    executor : concurrent.futures.Executor or None
        Where to run simulated trials.
    facts : dict
        Facts for the report header (time step, versions), filled by builders.
    cache : dict
        Results shared between sections.
    on_section : callable or None
        ``on_section(title)`` just before each section is built (progress display).
    measurements : str or None
        A measurement CSV of a prototype (:func:`analysis.calibrate.read_measurements`),
        shown against the model in the transmission-friction section.
    engine : planar_sim.engine.EngineSettings or None
        The physics engine of the simulated trials; :func:`~analysis.report.build_report` always
        sets it, and then the trials section also scores the design in the other engine. None:
        Pymunk alone, without the two-engine table.
    """

    design: GripperDesign
    label: str
    study: str | None = None
    storage: str | None = None
    trials: int = 4
    seed: int = 0
    quick: bool = False
    executor: Any = None
    facts: dict[str, str] = field(default_factory=dict)
    cache: dict[str, Any] = field(default_factory=dict)
    on_section: Callable[[str], None] | None = None
    engine: Any = None
    measurements: str | None = None


def _mm(name: str, v: float) -> float:
    return v * 1e3 if name in MM_FIELDS else (v * 1e-3 if name in N_PER_MM_FIELDS else v)


def _fmt(v: float, digits: int = 3) -> str:
    if v is None or not np.isfinite(v):
        return "-" if v is None or np.isnan(v) else ("inf" if v > 0 else "-inf")
    return f"{v:.{digits}g}"


def _design_arg(ctx: ReportContext) -> str:
    """What ``crawlergrip simulate --design`` takes for the reported design."""
    return "paper" if ctx.design == GripperDesign.paper_optimum() else "DESIGN_FILE"


def _findings(ctx: ReportContext) -> Any:
    """The report's :class:`~analysis.report.findings.Findings`, built once from the cached results."""
    if "findings" in ctx.cache:
        return ctx.cache["findings"]
    score = ctx.cache.get("score")
    if score is None:
        return None
    alt = ctx.cache.get("box_reach_alt") or (None, "")
    f = build_findings(
        ctx.design,
        score,
        strips=ctx.cache.get("strips"),
        reach=ctx.cache.get("box_reach"),
        reach_alt=alt[0],
        alt_label=alt[1],
        state_map=ctx.cache.get("grasp_state_map"),
        grasp=ctx.cache.get("parallel_grasp"),
        design_arg=_design_arg(ctx),
    )
    ctx.cache["findings"] = f
    return f


def _slug(s: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in s).strip("-")
