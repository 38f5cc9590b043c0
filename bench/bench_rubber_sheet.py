"""Benchmark: what it takes for the paper's design to lift the prototype's 3 mm rubber sheet.

Run ``nice -n 5 python bench/bench_rubber_sheet.py``. The paper's design with
tip radii 2-8 mm (0.5 mm steps) on ``sheet:150x3@rubber`` with 9, 15 (the
default) and 21 segments, seeds 0-3, the default protocol (disturbance on,
3 m cap); then the paper design (8 mm tip) with one change at a time to the
protocol or the contact model. A trial counts as a lift when the sheet is
held to at least 100 mm. Also the quasi-static limit for a rigid rubber
plate (``thin_plate_limit(design, "rubber")``) per tip radius.

Writes ``bench/results/rubber_sheet.md`` (atomically).
"""

from __future__ import annotations

import time
from pathlib import Path

from planar_sim.protocol import TrialProtocol
from planar_sim.trial import package_versions, run_trial
from tendon_model.design import GripperDesign
from tendon_model.io import atomic_write_text
from tendon_model.statics import thin_plate_limit

OUT = Path(__file__).resolve().parents[1] / "bench" / "results" / "rubber_sheet.md"
SHEET = "sheet:150x3{n}@rubber"
SEEDS = (0, 1, 2, 3)
LIFT = 0.100


def _cell(design: GripperDesign, spec: str, protocol: TrialProtocol) -> tuple[int, int, list[str]]:
    rs = [run_trial(design, spec, protocol, seed=s) for s in SEEDS]
    return sum(r.lift_height >= LIFT for r in rs), len(rs), [r.outcome for r in rs]


def main() -> None:
    t0 = time.perf_counter()
    paper = GripperDesign.paper_optimum()
    P = TrialProtocol()
    lines = [
        "# The 3 mm rubber sheet: what it takes to lift it",
        "",
        "`nice -n 5 python bench/bench_rubber_sheet.py`. Lifts of at least 100 mm out of 4 seeds "
        "(0-3), default protocol; the outcomes of the 15-segment sheet in brackets.",
        "",
        "| tip radius (mm) | rigid-plate metric (mm) | 9 segments | 15 segments (default) | 21 segments | "
        "outcomes, 15 segments |",
        "|---|---|---|---|---|---|",
    ]
    total = 0
    for k in range(4, 17):
        r = k / 2
        d = paper.replace(tip_radius=r * 1e-3)
        metric = float(thin_plate_limit(d, "rubber").thickness[0])
        cells, outs = [], []
        for n in (9, 15, 21):
            ok, m, o = _cell(d, SHEET.format(n="" if n == 15 else f"/{n}"), P)
            cells.append(f"{ok}/{m}")
            total += ok
            if n == 15:
                outs = o
        lines.append(f"| {r:g} | {metric * 1e3:.2f} | {' | '.join(cells)} | {', '.join(outs)} |")
    lines += ["", "The paper design (tip radius 8 mm, 15 segments) with one change:", ""]
    lines += ["| change | lifts | outcomes |", "|---|---|---|"]
    changes = {
        "none": P,
        "tip clearance 0.5 mm": P.replace(tip_clearance=0.5e-3),
        "tip clearance 0.25 mm": P.replace(tip_clearance=0.25e-3),
        "finger friction 1.0 (x2)": P.replace(friction_finger=1.0),
        "belt friction 2.0 (x2)": P.replace(friction_belt=2.0),
        "palm feedback until contact": P.replace(palm_feedback_until_contact=True),
        "tangential belt on the tip arc": P.replace(belt_tip_tangential=True),
    }
    for name, prot in changes.items():
        ok, m, o = _cell(paper, SHEET.format(n=""), prot)
        lines.append(f"| {name} | {ok}/{m} | {', '.join(o)} |")
    ok, m, o = _cell(paper, "box:150x3@rubber", P)
    lines.append(f"| rigid plate box:150x3@rubber instead | {ok}/{m} | {', '.join(o)} |")
    lines += ["", f"({package_versions()['crawlergrip']}, {time.perf_counter() - t0:.0f} s)", ""]
    text = "\n".join(lines)
    atomic_write_text(OUT, text)
    print(text)


if __name__ == "__main__":
    main()
