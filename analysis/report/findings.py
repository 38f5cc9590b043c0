"""What the report concludes: per-object verdicts and the conclusions, from the same results the figures show.

Every statement here is computed from one :class:`Findings` record, built once
from the section builders' results (the score, the traced trials behind the
filmstrips, the statics' draw-in reach, ejection map and parallel grasp). The
summary table, the conclusions, the lift table and the filmstrip captions all
read that record, so two parts of the report cannot disagree about how a trial
ended.

The words for how a trial ended are the simulator's own
(:data:`planar_sim.result.OUTCOMES`, :func:`planar_sim.result.stop_reason`).
Lengths are SI inside and mm in the text.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "HELD",
    "ObjectVerdict",
    "Findings",
    "plural",
    "simulate_command",
    "outcome_counts",
    "counts_text",
    "build_findings",
    "conclusions",
    "conclusions_table",
    "outcomes_cell",
    "CONCLUSION_COLUMNS",
]

#: Outcomes in which the hand held the object when the lift started.
HELD: tuple[str, ...] = ("power", "pinch")


def plural(n: int, word: str, many: str | None = None) -> str:
    """``"1 trial"``, ``"4 trials"``: a count with its noun in the right number."""
    return f"{n} {word if n == 1 else (many or word + 's')}"


def simulate_command(design_arg: str, obj: str, seed: int) -> str:
    """The ``crawlergrip simulate`` command that reruns one trial of the report.

    Parameters
    ----------
    design_arg : str
        What to pass as ``--design`` (``"paper"`` or a design file).
    obj : str
        Object spec, e.g. ``"cyl:20"``.
    seed : int
        The trial's simulation seed (:func:`analysis.scoring.trial_seeds`), not the base seed.
    """
    return f"crawlergrip simulate --design {design_arg} --object {obj} --seed {int(seed)}"


def outcome_counts(outcomes: Sequence[str]) -> dict[str, int]:
    """Outcome -> count, in order of first appearance."""
    return {k: list(outcomes).count(k) for k in dict.fromkeys(str(o) for o in outcomes)}


def counts_text(counts: Mapping[str, int]) -> str:
    """``"pinch x3, dropped x1"``."""
    return ", ".join(f"{k} x{v}" for k, v in counts.items())


@dataclass(frozen=True)
class ObjectVerdict:
    """How one object fared over its trials, and why, in words and numbers.

    Attributes
    ----------
    object : str
        Object spec.
    outcomes : list of str
        Outcome of each trial (:data:`planar_sim.result.OUTCOMES`).
    lift_heights : list of float
        Lift height of each trial, m.
    seeds : list of int
        Simulation seed of each trial (what ``crawlergrip simulate --seed`` takes).
    status : str
        ``"grasped"`` (every trial held), ``"unreliable"`` (some did) or ``"lost"`` (none did).
    ended : str
        How the trials ended, e.g. ``"pinch x4, lift 209-407 mm (mean 296 mm)"``.
    why : str
        The reason, from the statics where they explain it, else from the simulation.
    change : str
        Which parameter to move and by how much ("" when the report has nothing to propose).
    command : str
        The command that reruns the first trial.
    """

    object: str
    outcomes: list[str]
    lift_heights: list[float]
    seeds: list[int]
    status: str
    ended: str
    why: str
    change: str
    command: str

    @property
    def counts(self) -> dict[str, int]:
        """Outcome -> count."""
        return outcome_counts(self.outcomes)

    @property
    def mean_lift(self) -> float:
        """Mean lift height over the valid trials, m."""
        h = np.asarray(self.lift_heights, dtype=float)
        h = h[np.isfinite(h)]
        return float(h.mean()) if h.size else float("nan")

    @property
    def line(self) -> str:
        """The verdict in a few sentences: how it ended, why, what to change, how to rerun trial 1."""
        s = f"{self.object}: {self.status}, {self.ended}. {self.why}"
        if self.change:
            s += f" To change: {self.change}"
        if self.command:
            s += f" Rerun trial 1: {self.command}"
        return s


@dataclass
class Findings:
    """Everything the summary and the conclusions say, computed once.

    Attributes
    ----------
    verdicts : list of ObjectVerdict
        One per object, in the score's order.
    counts : dict of str to int
        Outcome -> number of trials over all objects.
    n_trials : int
        Trials per object.
    hold_share : float or None
        Share of the statics' ejection map (enveloping PP + DP grasps) that holds, 0-1.
    ejected_objects : list of str
        Objects with at least one simulated ``ejected`` trial.
    notes : list of str
        Disagreements found while gathering (e.g. a filmstrip trial that differs from the score's).
    """

    verdicts: list[ObjectVerdict]
    counts: dict[str, int]
    n_trials: int
    hold_share: float | None = None
    ejected_objects: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def lost(self) -> list[ObjectVerdict]:
        """Objects no trial held."""
        return [v for v in self.verdicts if v.status == "lost"]

    @property
    def grasped(self) -> list[ObjectVerdict]:
        """Objects every trial held."""
        return [v for v in self.verdicts if v.status == "grasped"]

    @property
    def unreliable(self) -> list[ObjectVerdict]:
        """Objects some but not all trials held."""
        return [v for v in self.verdicts if v.status == "unreliable"]

    def ejection_row(self) -> tuple[str, str]:
        """(quantity, reference) of the summary's ejection-map row, scoped so it cannot contradict a trial."""
        what = "quasi-static PP + DP grasps that hold (ejection map)"
        ref = "straight faces only, not tip pinches"
        if self.ejected_objects:
            ref += f"; {', '.join(self.ejected_objects)} ejected between the tips in the simulation"
        return what, ref


def _mm(v: float) -> str:
    return f"{1e3 * v:.0f}"


def _box_index(spec: Any, reach: Any) -> int | None:
    """Index of a box object in a :class:`~tendon_model.statics.BoxReach`, or None."""
    if reach is None or getattr(spec, "kind", "") != "box":
        return None
    for j, (w, h) in enumerate(zip(reach.widths, reach.thicknesses, strict=True)):
        if abs(float(w) - spec.width) < 1e-6 and abs(float(h) - spec.thickness) < 1e-6:
            return j
    return None


def _reach_reason(reach: Any, j: int) -> str:
    need, travel = float(reach.rise_needed[j]), float(reach.travel[j])
    if not np.isfinite(need):
        return "the hand cannot pinch this width in parallel, so the statics give no draw-in reach"
    if not bool(reach.transmittable[j]):
        return "the belt slips before it can draw the box in (statics: draw-in reach)"
    if not bool(reach.balanced[j]):
        return (
            "no power grasp: when the draw-in starts no lateral offset balances the two fingers, so "
            "finger 1 pushes the box towards finger 2 instead (statics: draw-in reach)"
        )
    if travel < need:
        return (
            f"no power grasp: the box must be drawn {_mm(need)} mm up to touch {reach.touches[j]}, the "
            f"crawler gives {travel * 1e3:.1f} mm by T_max (statics: draw-in reach)"
        )
    return (
        f"the statics' draw-in reach allows a power grasp ({_mm(need)} mm needed, {travel * 1e3:.1f} mm "
        "available), the simulation did not find it"
    )


def _reach_change(reach: Any, alt: Any, j: int, alt_label: str) -> str:
    """What would bring a flat box within the crawler's reach, from the statics (``alt``: the variant)."""
    if bool(reach.reachable[j]):
        return ""
    if alt is not None and np.isfinite(float(alt.rise_needed[j])):
        a_need, a_travel = float(alt.rise_needed[j]), float(alt.travel[j])
        if bool(alt.reachable[j]):
            return (
                f"{alt_label} brings it within reach: it then needs {_mm(a_need)} mm of the crawler's "
                f"{a_travel * 1e3:.1f} mm travel."
            )
        if bool(alt.balanced[j]) and bool(alt.transmittable[j]):
            return (
                f"{alt_label} lowers the rise needed to {_mm(a_need)} mm; it then still needs "
                f"{1e3 * (a_need - a_travel):.0f} mm more crawler travel than the {a_travel * 1e3:.1f} mm "
                "available."
            )
        return f"no parameter found: {alt_label} does not give the two fingers a lateral balance either."
    if bool(reach.balanced[j]) and np.isfinite(float(reach.rise_needed[j])):
        return f"{1e3 * (float(reach.rise_needed[j]) - float(reach.travel[j])):.0f} mm more crawler travel."
    return ""


def _grasp_force_at(grasp: Any, width: float) -> float | None:
    if grasp is None:
        return None
    w = np.asarray(grasp.width, dtype=float)
    ok = np.asarray(grasp.feasible, dtype=bool) & np.asarray(grasp.stopper_holds, dtype=bool)
    k = int(np.argmin(np.abs(w - width)))
    if abs(w[k] - width) > 0.003:
        return None
    return float(np.asarray(grasp.force, dtype=float)[k]) if ok[k] else float("nan")


def _verdict(
    design: Any,
    obj: Any,
    strip: Mapping[str, Any] | None,
    reach: Any,
    reach_alt: Any,
    alt_label: str,
    hold_share: float | None,
    grasp: Any,
    design_arg: str,
) -> ObjectVerdict:
    from planar_sim.objects import parse_object
    from planar_sim.result import stop_reason

    spec = parse_object(obj.object)
    outcomes = [str(o) for o in obj.outcomes]
    h = np.asarray(obj.lift_heights, dtype=float)
    n_held = sum(o in HELD for o in outcomes)
    status = "grasped" if n_held == len(outcomes) else ("lost" if n_held == 0 else "unreliable")
    counts = outcome_counts(outcomes)
    fin = h[np.isfinite(h)]
    if n_held:
        lifts = (
            f"lift {_mm(fin.min())}-{_mm(fin.max())} mm (mean {_mm(fin.mean())} mm)"
            if fin.size > 1
            else f"lift {_mm(fin.mean())} mm"
        )
        ended = f"{counts_text(counts)}, {lifts}"
    else:
        ended = counts_text(counts)
    if strip and strip.get("ended_by"):
        ended += f"; trial 1 stopped because {stop_reason(strip['ended_by'])}"
    why: list[str] = []
    change = ""
    j = _box_index(spec, reach)
    if "power" in counts:
        touch = " ".join((strip or {}).get("contacts", [])) or "a PP or the palm"
        why.append(f"Drawn in to a power grasp ({touch}) in {plural(counts['power'], 'trial')}.")
    if "pinch" in counts:
        held = "Held between the DPs only (pinch)"
        if j is not None:
            why.append(f"{held}: {_reach_reason(reach, j)}.")
            change = _reach_change(reach, reach_alt, j, alt_label)
        else:
            why.append(f"{held}; the statics' draw-in reach covers flat boxes only.")
    if "ejected" in counts:
        share = f"{100 * hold_share:.0f} % of" if hold_share is not None else "the"
        why.append(
            "Ejected: the closing pushed the object out of the hand. The statics' ejection map "
            f"({share} enveloping PP + DP grasps hold) does not cover this: a round object pinched "
            "between the two round fingertips (convex on convex) is squeezed out as the crawler pulls "
            "in mode (b) (docs/simulation.md), a contact the quasi-static map of straight faces does not "
            "model."
        )
    if "dropped" in counts:
        thin = spec.kind == "cyl" and spec.width <= design.tip_radius + 1e-9
        f_par = _grasp_force_at(grasp, spec.width)
        s = "Dropped: nothing held it when the lift was to start (or it rose less than 5 mm)."
        if thin:
            s += (
                f" Its diameter ({_mm(spec.width)} mm) is no larger than the fingertip radius "
                f"({_mm(design.tip_radius)} mm), the paper's stated lower limit: the round tips close "
                "over it."
            )
            change = (
                f"a fingertip radius below {_mm(spec.width)} mm (tip_radius, a constant of the model, "
                "not checked by the statics)."
            )
        if f_par is not None and np.isfinite(f_par):
            s += (
                f" The statics' parallel pinch at this width holds ({f_par:.0f} N at T_max), so the loss is "
                "not a shortfall of grasp force."
            )
        elif not thin:
            s += (
                " The statics checked here (draw-in reach of flat boxes, ejection map, parallel pinch) "
                "do not "
                "explain it; see its filmstrip."
            )
        why.append(s)
    if "invalid" in counts:
        why.append("Invalid trials: the simulation became unphysical (never scored).")
    seeds = [int(s) for s in obj.seeds]
    return ObjectVerdict(
        object=str(obj.object),
        outcomes=outcomes,
        lift_heights=[float(v) for v in h],
        seeds=seeds,
        status=status,
        ended=ended,
        why=" ".join(why),
        change=change,
        command=simulate_command(design_arg, str(obj.object), seeds[0]) if seeds else "",
    )


def build_findings(
    design: Any,
    score: Any,
    strips: Mapping[str, Mapping[str, Any]] | None = None,
    reach: Any = None,
    reach_alt: Any = None,
    alt_label: str = "",
    state_map: Any = None,
    grasp: Any = None,
    design_arg: str = "paper",
) -> Findings:
    """Gather the verdicts and counts the report states.

    Parameters
    ----------
    design : GripperDesign
        The design (SI).
    score : DesignScore
        :func:`analysis.scoring.score_design`'s result (the lift table and dot plot show it).
    strips : mapping of str to dict, optional
        Object -> the traced first trial behind its filmstrip (``outcome``, ``lift_height`` in m,
        ``ended_by``, ``contacts``, ``seed``).
    reach, reach_alt : BoxReach, optional
        :func:`tendon_model.statics.box_reach` of the design and of a variant (``alt_label`` names it).
    state_map : GraspStateMap, optional
        The ejection map; its share of holding contact pairs is quoted.
    grasp : ParallelGraspResult, optional
        Free-crawler parallel grasp over widths, m / N.
    design_arg : str
        What ``crawlergrip simulate --design`` takes for this design.

    Returns
    -------
    Findings
    """
    hold = None if state_map is None else float(np.mean(np.asarray(state_map.state) == 0))
    strips = strips or {}
    verdicts = [
        _verdict(design, o, strips.get(o.object), reach, reach_alt, alt_label, hold, grasp, design_arg)
        for o in score.objects
    ]
    counts: dict[str, int] = {}
    for v in verdicts:
        for k, c in v.counts.items():
            counts[k] = counts.get(k, 0) + c
    notes = []
    for v in verdicts:
        r = strips.get(v.object)
        if r is None or not v.outcomes:
            continue
        same = r.get("outcome") == v.outcomes[0] and abs(float(r["lift_height"]) - v.lift_heights[0]) < 5e-4
        if not same:
            notes.append(
                f"The filmstrip trial of {v.object} (seed {r.get('seed')}) ended {r.get('outcome')}, lift "
                f"{_mm(float(r['lift_height']))} mm, but the score's first trial ended {v.outcomes[0]}, "
                f"lift {_mm(v.lift_heights[0])} mm."
            )
    return Findings(
        verdicts=verdicts,
        counts=counts,
        n_trials=int(score.trials) if hasattr(score, "trials") else len(verdicts[0].outcomes),
        hold_share=hold,
        ejected_objects=[v.object for v in verdicts if "ejected" in v.counts],
        notes=notes,
    )


def conclusions(f: Findings, label: str, score: float | None = None) -> list[str]:
    """The overall verdict above the conclusions table: at most three sentences, as one paragraph.

    What each object did, why and what to change is in :func:`conclusions_table` (one row per
    object) and, in full, in the object's filmstrip caption.

    Parameters
    ----------
    f : Findings
        What the report found.
    label : str
        The design's name.
    score : float, optional
        The design's score (paper eq. 11), quoted when given.

    Returns
    -------
    list of str
        One paragraph of one to three sentences.
    """
    n = len(f.verdicts)
    total = sum(f.counts.values())
    held = f"holds {len(f.grasped)} of {n} objects in every trial"
    if f.unreliable:
        held += f", {len(f.unreliable)} only in some"
    held += f" and loses {len(f.lost)}" if f.lost else " and loses none"
    detail = plural(f.n_trials, "trial") + " per object"
    if score is not None:
        detail += f"; score (paper eq. 11) {score:.4g}"
    out = [f"Design '{label}' {held} ({detail})."]
    n_power = f.counts.get("power", 0)
    if total and n_power == total:
        out.append(f"All {plural(total, 'trial')} ended in a power grasp (drawn in to a PP or the palm).")
    elif total:
        some = f"{n_power} of the {total} trials" if n_power else f"None of the {total} trials"
        out.append(
            f"{some} ended in a power grasp (drawn in to a PP or the palm); every other trial that held "
            "was a pinch between the DPs."
        )
    if f.hold_share is not None:
        cover = (
            f"the simulated ejections of {', '.join(f.ejected_objects)} are pinches on the round tips, "
            "outside it, so the two results do not contradict each other"
            if f.ejected_objects
            else "no simulated trial was ejected"
        )
        out.append(
            f"The ejection map (section 'Grasp states') finds {100 * f.hold_share:.0f} % of finger 1's "
            f"quasi-static enveloping grasps (PP + DP contacts on straight faces) holding; {cover}."
        )
    return [" ".join(out)]


#: Columns of :func:`conclusions_table`.
CONCLUSION_COLUMNS: tuple[str, ...] = ("object", "verdict", "mean lift h (mm)", "outcomes", "what to change")


def outcomes_cell(counts: Mapping[str, int]) -> str:
    """``"pinch 3 · dropped 1"``: an object's outcome counts for a table cell."""
    return " \u00b7 ".join(f"{k} {v}" for k, v in counts.items())


def conclusions_table(f: Findings) -> tuple[list[list[str]], list[str]]:
    """The conclusions table: one row per object, in the score's order, and each row's flag.

    Columns (:data:`CONCLUSION_COLUMNS`): the object; its verdict (``grasped``, ``unreliable``,
    ``lost``); its mean lift height over the valid trials, mm ("-" without one); its outcome
    counts; and what to change, from the statics where they decide it ("-" when the object is
    held in every trial, else the change the findings compute, or that none was found).

    Returns
    -------
    (rows, flags)
        Cell text per row, and ``"good"`` (grasped) or ``"bad"`` per row.
    """
    rows, flags = [], []
    for v in f.verdicts:
        h = v.mean_lift
        if v.change:
            change = v.change.rstrip(".")
        elif v.status == "grasped":
            change = "-"
        else:
            change = "none found by the statics (see its filmstrip)"
        rows.append([v.object, v.status, _mm(h) if np.isfinite(h) else "-", outcomes_cell(v.counts), change])
        flags.append("good" if v.status == "grasped" else "bad")
    return rows, flags
