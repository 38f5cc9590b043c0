"""Benchmark: whole trials with the compiled loop (planar_sim.jit) against the Python loop, same run.

Run ``python bench/bench_compiled_loop.py`` (``--rounds N``, default 5) in an environment with
numba (the ``jit``, ``dev`` or ``bench`` extra). Writes ``bench/results/compiled_loop.md``.

For the paper design on the seven paper objects (seed 0) it runs every trial with the
compiled loop off and on, in alternating rounds in one process (after a warm-up that
compiles the kernel), and reports per object: whether the two results are the same bit for
bit (every field but ``wall_time``, traces included), how many loop steps ran compiled, the
fastest and median trial times and their ratio; then one design score (7 objects x 4
trials, one worker, branched lifts) off and on, alternating; and what the first compiled
trial of a fresh process costs (numba's import and compilation), measured in a child
process. Timings are never asserted in tests.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from analysis.scoring import score_design
from planar_sim import jit, run_trial
from planar_sim.objects import PAPER_OBJECTS
from planar_sim.trial import package_versions
from tendon_model.design import GripperDesign

_FIRST = (
    "import time\n"
    "t0 = time.perf_counter()\n"
    "from planar_sim import jit, run_trial\n"
    "t1 = time.perf_counter()\n"
    "jit.enable(True)\n"
    "t2 = time.perf_counter()\n"
    "run_trial('paper', 'box:50x10', seed=0)\n"
    "t3 = time.perf_counter()\n"
    "run_trial('paper', 'box:50x10', seed=0)\n"
    "t4 = time.perf_counter()\n"
    "print(t1 - t0, t2 - t1, t3 - t2, t4 - t3)\n"
)


def _same(a, b) -> bool:
    da, db = dataclasses.asdict(a), dataclasses.asdict(b)
    da.pop("wall_time")
    db.pop("wall_time")
    ta, tb = da.pop("traces") or {}, db.pop("traces") or {}
    return da == db and set(ta) == set(tb) and all(np.array_equal(ta[k], tb[k]) for k in ta)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds per object (default 5)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "compiled_loop.md"))
    args = ap.parse_args()
    why = jit.available()
    if why:
        sys.exit(f"bench_compiled_loop.py: the compiled loop cannot run here: {why}")
    load0 = "{:.2f} / {:.2f} / {:.2f}".format(*os.getloadavg())
    first = subprocess.run([sys.executable, "-c", _FIRST], capture_output=True, text=True, check=True)
    t_import, t_enable, t_first, t_second = (float(x) for x in first.stdout.split())
    design = GripperDesign.paper_optimum()
    jit.enable(True)
    run_trial(design, "box:50x10", seed=0)  # warm-up
    rows = []
    for obj in PAPER_OBJECTS:
        jit.enable(False)
        plain = run_trial(design, obj, seed=0, trace=True)
        jit.enable(True)
        s0 = jit.stats["steps"]
        fast = run_trial(design, obj, seed=0, trace=True)
        compiled_steps = jit.stats["steps"] - s0
        times: dict[bool, list[float]] = {False: [], True: []}
        for r in range(args.rounds):
            for on in (False, True) if r % 2 == 0 else (True, False):
                jit.enable(on)
                t = time.perf_counter()
                run_trial(design, obj, seed=0)
                times[on].append(time.perf_counter() - t)
        rows.append((obj, _same(plain, fast), plain.steps, compiled_steps, times))
        print(obj, "same" if rows[-1][1] else "DIFFERENT", file=sys.stderr)
    scores: dict[bool, list[float]] = {False: [], True: []}
    values = set()
    for r in range(3):
        for on in (False, True) if r % 2 == 0 else (True, False):
            jit.enable(on)
            t = time.perf_counter()
            sc = score_design(design, trials=4, seed=0, workers=1)
            scores[on].append(time.perf_counter() - t)
            values.add(sc.score)
    jit.enable(False)
    shown = ", ".join(f"{v:.6f}" for v in sorted(values))
    import numba

    versions = dict(package_versions(), numba=numba.__version__)
    lines = [
        "# Whole trials with the compiled loop against the Python loop (same run)",
        "",
        f"Measured {datetime.date.today().isoformat()} on {platform.machine()}, {os.cpu_count()} cores; "
        f"load average {load0} at the start. Versions: {versions}. "
        f"`python bench/bench_compiled_loop.py --rounds {args.rounds}`; paper design, default protocol, "
        "seed 0; each trial alternately with the compiled loop off and on (`planar_sim.jit.enable`), "
        "in one process after a warm-up. Only the ratios transfer between machines.",
        "",
        "| object | same result bit for bit (traces too) | loop steps | of them compiled "
        "| Python loop, fastest / median (ms) | compiled loop, fastest / median (ms) "
        "| speed-up, fastest | speed-up, medians |",
        "|---|---|---|---|---|---|---|---|",
    ]
    tot = {False: 0.0, True: 0.0}
    for obj, same, steps, n_c, times in rows:
        p, c = min(times[False]), min(times[True])
        pm, cm = statistics.median(times[False]), statistics.median(times[True])
        tot[False] += p
        tot[True] += c
        lines.append(
            f"| {obj} | {'yes' if same else '**no**'} | {steps} | {n_c} | {p * 1e3:.1f} / {pm * 1e3:.1f} "
            f"| {c * 1e3:.1f} / {cm * 1e3:.1f} | {p / c:.2f}x | {pm / cm:.2f}x |"
        )
    lines += [
        f"| all seven (sums of the fastest) | | | | {tot[False] * 1e3:.1f} | {tot[True] * 1e3:.1f} "
        f"| {tot[False] / tot[True]:.2f}x | |",
        "",
        "The steps between two checks run compiled; every `check_every`-th step, the ramp's and the "
        "hold's last steps, a capped lift's last step and the object tests of a lift step whose object "
        "is falling or near the ground run in the Python loop as before.",
        "",
        f"One design score (`score_design`, 7 objects x 4 trials, one worker; its lifts branch from "
        f"one shared closing per object), 3 alternating rounds: {min(scores[False]):.2f} s with the "
        f"Python loop, {min(scores[True]):.2f} s compiled (fastest), "
        f"**{min(scores[False]) / min(scores[True]):.2f}x**; the score "
        f"{'is the same' if len(values) == 1 else '**differs**'} ({shown}).",
        "",
        f"A fresh process (`python -c`, box:50x10): importing planar_sim {t_import:.2f} s; "
        f"`jit.enable(True)` (numba's import and the kernel's compilation) {t_enable:.2f} s; the "
        f"first trial {t_first:.3f} s, the second {t_second:.3f} s.",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
