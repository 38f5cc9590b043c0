"""Benchmark: the quasi-static thin-object limit against simulated sweeps over plate thickness.

Run ``nice -n 5 python bench/bench_thin_limit.py`` (``--jobs J`` processes,
default 1). For ten designs (the paper's design with tip radii 2-12 mm, and
four designs of ``DESIGN_SPACE.sample(16, seed=3)`` that open wider than the
plate, with tip radii 3-9 mm) it simulates lift-off trials
(:func:`analysis.prototype.liftoff_protocol`: no disturbance, 50 mm cap) of
rigid plates ``box:100xT`` of the default material, T = 1-20 mm in 1 mm steps,
and compares the thinnest lifted plate with
:func:`tendon_model.statics.thin.thin_plate_limit`. The metric's sweep point is
the first thickness of the sweep at or above it; the target is that it is
within one step of the simulated limit for at least 8 of the 10 designs.
Two extra rows sweep 3 mm rubber-like plates (``@rubber``) on the paper design.

Writes ``bench/results/thin_limit.md`` (atomically).
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from analysis.prototype import LIFTED, thin_limit_sweep
from planar_sim.trial import package_versions
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.io import atomic_write_text
from tendon_model.kinematics import aperture, initial_pose
from tendon_model.statics.thin import thin_plate_limit

_ROOT = Path(__file__).resolve().parents[1]
OUT = _ROOT / "bench" / "results" / "thin_limit.md"
LENGTH = 0.100
STEP = 1e-3
THICKNESSES = tuple(k * STEP for k in range(1, 21))
_CODE = {"pinch": "p", "power": "w", "dropped": "d", "ejected": "e", "invalid": "i"}


def designs() -> list[tuple[str, GripperDesign]]:
    """The ten designs of the comparison, labelled."""
    paper = GripperDesign.paper_optimum()
    out = [(f"paper, r = {r:g} mm", paper.replace(tip_radius=r * 1e-3)) for r in (2, 4, 6, 8, 10, 12)]
    radii = iter((3, 5, 7, 9))
    for i, x in enumerate(DESIGN_SPACE.sample(16, seed=3)):
        d = GripperDesign.from_vector(x)
        if float(aperture(d, initial_pose(d))) < LENGTH + 0.01:
            continue
        r = next(radii, None)
        if r is None:
            break
        out.append((f"sample {i}, r = {r} mm", d.replace(tip_radius=r * 1e-3)))
    return out


def _row(args):
    label, design, plate = args
    t0 = time.perf_counter()
    sweep = thin_limit_sweep(design, plate, THICKNESSES, LENGTH)
    metric = float(thin_plate_limit(design, plate, length=LENGTH).thickness[0])
    return label, plate, sweep, metric, time.perf_counter() - t0


def sweep_point(metric: float) -> float:
    """The first sweep thickness at or above the metric, m (inf if none)."""
    return next((t for t in THICKNESSES if t >= metric - 1e-12), math.inf)


def within_one_step(metric: float, simulated: float) -> bool:
    """Whether the metric's sweep point is within one step of the simulated limit."""
    p = sweep_point(metric)
    if math.isinf(p) or math.isinf(simulated):
        return math.isinf(p) and math.isinf(simulated)
    return abs(p - simulated) <= STEP * 1.0001


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args()
    t0 = time.perf_counter()
    tasks = [(label, d, "default") for label, d in designs()]
    paper = GripperDesign.paper_optimum()
    tasks += [
        ("paper, r = 8 mm", paper, "rubber"),
        ("paper, r = 4 mm", paper.replace(tip_radius=0.004), "rubber"),
    ]
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as ex:
            rows = list(ex.map(_row, tasks))
    else:
        rows = [_row(t) for t in tasks]
    mm = lambda v: "none" if math.isinf(v) else f"{v * 1e3:.3g}"  # noqa: E731
    lines = [
        "# Thin-object limit: metric against simulated sweeps",
        "",
        f"`nice -n 5 python bench/bench_thin_limit.py` ({package_versions()['crawlergrip']}, "
        f"{time.perf_counter() - t0:.0f} s). Plates `box:100xT` of the default material (and two rows of "
        "`@rubber`), T = 1-20 mm in 1 mm steps, lift-off trials (no disturbance, 50 mm cap, seed 0); "
        f"lifted = held to {LIFTED * 1e3:g} mm. Metric: `tendon_model.statics.thin.thin_plate_limit` "
        "(tip clearance 1 mm, plate 100 mm long); its sweep point is the first swept thickness at or "
        "above it.",
        "",
        "| design | plate | metric (mm) | metric's sweep point (mm) | simulated limit (mm) | "
        "within one step | sweep (T mm: outcome, lift mm) |",
        "|---|---|---|---|---|---|---|",
    ]
    hits = 0
    n_main = 0
    for label, plate, sweep, metric, _ in rows:
        ok = within_one_step(metric, sweep.limit)
        if plate == "default":
            n_main += 1
            hits += ok
        cells = " ".join(
            f"{t * 1e3:.0f}:{_CODE[o]}{h * 1e3:.0f}"
            for t, o, h in zip(sweep.thicknesses, sweep.outcomes, sweep.lifts, strict=True)
            if t <= 0.012
        )
        lines.append(
            f"| {label} | {plate} | {mm(metric)} | {mm(sweep_point(metric))} | {mm(sweep.limit)} | "
            f"{'yes' if ok else 'no'} | {cells} |"
        )
    all_thick = all(
        ok for _, _, sw, _, _ in rows for t, ok in zip(sw.thicknesses, sw.lifted(), strict=True) if t > 0.012
    )
    thicker = (
        "every thicker plate was lifted in every row"
        if all_thick
        else ("some rows did not lift thicker plates either: their simulated limit is the first lifted one")
    )
    lines += [
        "",
        f"**{hits} of {n_main}** designs (default-material plates) within one step (target: at least 8).",
        "",
        f"Sweep cells up to 12 mm ({thicker}): outcome initial "
        "(p pinch, w power, d dropped, e ejected, i invalid) and lift in mm; a pinch of a few mm is a "
        "plate that rose and slipped out of the tips.",
        "",
    ]
    text = "\n".join(lines)
    atomic_write_text(OUT, text)
    print(text)
    errs = [r[3] - r[2].limit for r in rows if r[1] == "default" and np.isfinite(r[2].limit)]
    print(f"metric - simulated: mean {np.mean(errs) * 1e3:.2f} mm")


if __name__ == "__main__":
    main()
