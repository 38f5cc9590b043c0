"""Benchmark: how much crawler travel the paper design needs to draw the boxes into a power grasp.

Run ``python bench/bench_travel.py`` (options: ``--seeds S``, ``--jobs J``).
Starts from the paper's optimum (Table I, this project's defaults otherwise)
and changes one thing at a time: the slider stroke ``x_max`` together with the
slider rate ``k_s`` (they set the crawler's travel budget), and the DP length
``l_D`` (it sets how far the object must be drawn to reach a PP). Each variant
runs the four paper boxes with seeds ``0..S-1``. Prints and writes
``bench/results/travel.md``: per variant and box the quasi-static prediction
(:func:`tendon_model.statics.box_reach`: the rise a PP needs, the crawler's
travel, reachable or not) next to the simulation (outcomes, mean lift, slider
travel, and how far the box was raised and tilted at lift start). Nothing
here is asserted in tests; it is the evidence behind docs/simulation.md's
"Why the paper's power grasps are not reached".
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from planar_sim.protocol import TrialProtocol
from planar_sim.trial import package_versions, run_trial
from tendon_model import statics
from tendon_model.design import GripperDesign

BOXES = ("box:50x10", "box:50x30", "box:150x10", "box:150x30")
BOX_SIZES = ((0.05, 0.01), (0.05, 0.03), (0.15, 0.01), (0.15, 0.03))  # the same, (width, thickness) m

#: (label, field overrides in SI). The first row is the paper design itself.
VARIANTS: tuple[tuple[str, dict[str, float]], ...] = (
    ("paper (k_s 3.1 N/mm, x_max 20 mm, l_D 74 mm)", {}),
    *(
        (f"k_s {k:g} N/mm, x_max {x:g} mm", {"k_s": k * 1e3, "x_max": x * 1e-3})
        for k in (3.1, 2.0, 1.5, 1.0)
        for x in (20, 30, 50, 75)
        if (k, x) != (3.1, 20)
    ),
    *((f"l_D {ld:g} mm", {"l_D": ld * 1e-3}) for ld in (40, 50, 60, 70)),
)


def _one(
    job: tuple[int, dict[str, float], str, int],
) -> tuple[int, str, int, str, float, float, float, float]:
    """One trial; returns (variant, box, seed, outcome, lift m, slider travel m, rise m, tilt deg)."""
    i, overrides, box, seed = job
    design = dataclasses.replace(GripperDesign.paper_optimum(), **overrides)
    r = run_trial(design, box, seed=seed, trace=True)
    tr = r.traces
    t = np.asarray(tr["t"])
    k = min(int(np.searchsorted(t, r.closing_time)), len(t) - 1)
    rise = float(tr["obj_y"][k] - tr["obj_y"][0])
    # Pymunk angles are counter-clockwise positive; the paper's draw-in turns the box clockwise.
    tilt = -float(np.degrees(tr["obj_angle"][k] - tr["obj_angle"][0]))
    return i, box, seed, r.outcome, r.lift_height, r.slider_travel, rise, tilt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4, help="seeds 0..S-1 per box (default 4)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "travel.md"))
    args = ap.parse_args()

    jobs = [(i, ov, box, s) for i, (_, ov) in enumerate(VARIANTS) for box in BOXES for s in range(args.seeds)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as ex:
        results = list(ex.map(_one, jobs, chunksize=4))
    took = time.perf_counter() - t0

    cells: dict[tuple[int, str], list] = {}
    for i, box, _seed, outcome, lift, travel, rise, tilt in results:
        cells.setdefault((i, box), []).append((outcome, lift, travel, rise, tilt))

    paper = GripperDesign.paper_optimum()
    lines = [
        "# Crawler travel and the power grasp (paper design, one change at a time)",
        "",
        f"versions: {package_versions()}; default protocol (dt = {TrialProtocol().dt * 1e3:g} ms, "
        f"T_max = {GripperDesign.paper_optimum().T_max:g} N), seeds 0-{args.seeds - 1}; "
        f"{len(jobs)} trials in {took:.0f} s on {args.jobs} processes.",
        "",
        "Statics (`tendon_model.statics.box_reach`, centred parallel pinch, box flat): needed = rise "
        "that brings the box to a PP; travel = crawler travel by T_max against the box's weight; "
        "reach = travel >= needed, belt not slipping, fingers balanced laterally (n/b: no lateral "
        "balance, finger 1 pushes the box sideways). Simulation: slider = largest slider position; "
        "rise and tilt = the box's centre height gain and clockwise turn at lift start (means over seeds).",
        "",
        "| variant | box | needed (mm) | travel (mm) | reach | outcomes | mean lift (mm) | slider (mm) "
        "| rise (mm) | tilt (deg) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for i, (label, ov) in enumerate(VARIANTS):
        reach = statics.box_reach(dataclasses.replace(paper, **ov), boxes=BOX_SIZES)
        for j, box in enumerate(BOXES):
            rows = cells[(i, box)]
            counts = Counter(r[0] for r in rows)
            outc = ", ".join(f"{name} x{n}" for name, n in sorted(counts.items()))
            mean = [statistics.mean(r[j] for r in rows) for j in range(1, 5)]
            ok = "yes" if reach.reachable[j] else ("n/b" if not reach.balanced[j] else "no")
            lines.append(
                f"| {label} | {box} | {reach.rise_needed[j] * 1e3:.0f} | {reach.travel[j] * 1e3:.1f} | {ok} "
                f"| {outc} | {mean[0] * 1e3:.0f} | {mean[1] * 1e3:.1f} | {mean[2] * 1e3:.1f} "
                f"| {mean[3]:.1f} |"
            )
    lines.append("")
    text = "\n".join(lines)
    print(text)
    Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
