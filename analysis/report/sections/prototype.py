"""The report section "The prototype's experiments": the paper's section V simulated; the thin limit."""

from __future__ import annotations

import math

from ..document import Section
from ..findings import plural
from ._context import ReportContext


def build_prototype(ctx: ReportContext, sec: Section) -> None:
    """The prototype's experiments beside the paper's outcomes; the design's thin-object limit."""
    from planar_sim.objects import PROTOTYPE_EXPERIMENTS

    sec.paragraphs.append(
        "Besides its grasp-force measurement the paper reports what the built prototype did (section V): "
        "it lifted a 3 mm rubber sheet and a softcover book lying on a flat surface, drew a cylinder lying "
        "on the surface up into a power grasp and enveloped small objects. The objects below stand for "
        "them (the paper gives few dimensions; docs/simulation.md gives the reading). Sheets picked from "
        "the top, its fifth experiment, are not simulated: the trial always closes from the side on an "
        f"object lying flat. {plural(ctx.trials, 'trial')} per experiment, the score's protocol."
    )
    with sec.attempt("the prototype's experiments (analysis.scoring.score_design)"):
        from analysis.scoring import score_design

        s = score_design(
            ctx.design, [e.spec for e in PROTOTYPE_EXPERIMENTS], trials=ctx.trials, seed=ctx.seed,
            executor=ctx.executor,
        )  # fmt: skip
        rows = []
        same = 0
        for e, o in zip(PROTOTYPE_EXPERIMENTS, s.objects, strict=True):
            h = o.mean_lift_height
            same += all(x == e.paper_outcome for x in o.outcomes)
            rows.append(
                [
                    e.name.replace("_", " "),
                    o.object,
                    e.paper_outcome,
                    ", ".join(o.outcomes),
                    f"{1e3 * h:.0f}" if math.isfinite(h) else "invalid",
                ]
            )
        sec.add_table(
            "prototype",
            "The prototype's experiments: what the hardware did (paper) and what the simulation does "
            "(one outcome per trial).",
            ["experiment", "object", "paper", "simulated outcomes", "mean lift (mm)"],
            rows,
        )
        pinched = [
            e.name.replace("_", " ")
            for e, o in zip(PROTOTYPE_EXPERIMENTS, s.objects, strict=True)
            if not e.spec.startswith("sheet:") and set(o.outcomes) == {"pinch"}
        ]
        text = (
            f"The simulation reproduces {same} of {len(rows)} experiments with the paper's outcome in every "
            "trial. At these solver settings the flexible rubber sheet is a knife edge (the chain's segment "
            "count and a 0.5 mm change of the tip radius flip it between dropped and lifted); at the "
            "reference settings (dt/4, 100 iterations) Table I's design lifts it, and the same design "
            "with a 6 mm tip gives the paper's power grasp (bench/results/prototype.md)."
        )
        if pinched:
            text += (
                f" Pinched, not drawn into a power grasp: {', '.join(pinched)}. For Table I's design the "
                "crawler's travel is shorter than the rise to a proximal phalanx (docs/simulation.md, "
                "'Draw-in under gravity')."
            )
        sec.paragraphs.append(text)
    with sec.attempt("the thin-object limit (tendon_model.statics.thin_plate_limit)"):
        from tendon_model.statics import thin_plate_limit

        rows = []
        for plate in ("default", "rubber", "paper", "steel"):
            r = thin_plate_limit(ctx.design, plate)
            t = float(r.thickness[0])
            rows.append([plate, f"{1e3 * t:.1f}" if math.isfinite(t) else "none", f"{r.grasp_force[0]:.1f}"])
        sec.add_table(
            "thin-limit",
            "The thinnest rigid plate (150 mm long) of each material the design lifts off a flat surface, "
            "quasi-static: each fingertip must carry half the plate's weight inside its friction cone at "
            "the corner it touches (docs/statics.md).",
            ["plate material", "thinnest plate (mm)", "grasp force at the tip (N)"],
            rows,
        )
        sec.paragraphs.append(
            "Against simulated sweeps over thickness (bench/results/thin_limit.md) the metric is within 1 mm "
            "for 7 of 10 designs and otherwise optimistic by 2-6 mm: in the simulation the crawler runs "
            "during the lift and tilts a thin plate out of the tips."
        )
