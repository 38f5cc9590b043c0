"""Benchmark: wall time of whole grasp trials at the default protocol, and 1- vs 2-process throughput.

Run ``python bench/bench_sim.py`` (optionally ``--repeats N``). Prints and
writes ``bench/results/sim.md``: per paper object the steps, the median wall
time of a trial, steps/s, outcome and lift over 4 seeds; then the throughput
of the 28 trials (7 objects x 4 seeds) in one process and in two.
Timings are never asserted in tests.

``--baseline PATH`` instead compares this checkout with another one (for
example ``git worktree add ../baseline <commit>``) in the same run: child
processes alternate (ABAB, ``--rounds`` each), every child warms up and then
times one trial of each object and seed, and the table gives the per-object
median wall time of each checkout and their ratio. Only the ratio transfers
between machines.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from planar_sim.objects import PAPER_OBJECTS
from planar_sim.protocol import TrialProtocol
from planar_sim.trial import package_versions, run_trial
from tendon_model.design import GripperDesign

SEEDS = (0, 1, 2, 3)


def _one(job: tuple[str, int]) -> tuple[str, int, float, int, str, float]:
    obj, seed = job
    r = run_trial(GripperDesign.paper_optimum(), obj, seed=seed)
    return obj, seed, r.wall_time, r.steps, r.outcome, r.lift_height


def _warm(_: int = 0) -> int:
    run_trial(GripperDesign.paper_optimum(), "cyl:20", seed=0)
    return 0


def _child(seeds: int) -> None:
    """Time one trial of each object and seed, then one design score, in this process; print JSON.

    The score is ``analysis.scoring.score_design`` of the paper design (the paper objects x
    ``seeds`` trials, one worker) as that checkout runs it (0.2 branches the lifts).
    """
    from analysis.scoring import score_design

    _warm()
    out = {}
    for obj in PAPER_OBJECTS:
        times = []
        for seed in range(seeds):
            t0 = time.perf_counter()
            r = run_trial(GripperDesign.paper_optimum(), obj, seed=seed)
            times.append((time.perf_counter() - t0, r.steps * r.dt))
        out[obj] = times
    t0 = time.perf_counter()
    s = score_design(GripperDesign.paper_optimum(), trials=seeds, seed=0, workers=1)
    out["__score__"] = [(time.perf_counter() - t0, float(s.score))]
    print(json.dumps(out))


def compare(baseline: str, rounds: int, seeds: int, out: str) -> None:
    """Same-run comparison of this checkout against ``baseline`` (a checkout's root folder)."""
    me = str(Path(__file__).resolve())
    runs: dict[str, dict[str, list[tuple[float, float]]]] = {"this": {}, "baseline": {}}
    for r in range(rounds):
        for label in ("this", "baseline") if r % 2 == 0 else ("baseline", "this"):
            env = dict(os.environ)
            # Each side imports its own checkout (this one: the folder above bench/), not whatever
            # the interpreter has installed (an editable install may point at another worktree).
            root = Path(baseline).resolve() if label == "baseline" else Path(me).parents[1]
            env["PYTHONPATH"] = str(root)
            res = subprocess.run(
                [sys.executable, me, "--child", "--seeds", str(seeds)],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
            for obj, times in json.loads(res.stdout.strip().splitlines()[-1]).items():
                runs[label].setdefault(obj, []).extend(times)
        print(f"round {r + 1}/{rounds} done", file=sys.stderr, flush=True)
    lines = [
        "# Trial cost against a baseline checkout (paper design, default protocol of each)",
        "",
        f"versions: {package_versions()}; baseline: `{Path(baseline).name}`; {rounds} rounds of child "
        f"processes alternating ABAB, each timing one trial per object and seed 0-{seeds - 1} after a "
        "warm-up trial. Medians over all rounds and seeds. Ratios transfer between machines; "
        "absolute times do not.",
        "",
        "Trials of one object can last longer in one checkout than in the other (a different "
        "outcome, a longer lift), so the table gives the cost per trial and per simulated second.",
        "",
        "| object | this (ms/trial) | baseline (ms/trial) | ratio per trial | this (ms per simulated s) "
        "| baseline (ms per simulated s) | ratio per simulated s |",
        "|---|---|---|---|---|---|---|",
    ]
    tot = {"this": [0.0, 0.0], "baseline": [0.0, 0.0]}
    for obj in PAPER_OBJECTS:
        row = []
        for label in ("this", "baseline"):
            wall = statistics.median(w for w, _ in runs[label][obj])
            rate = statistics.median(w / t for w, t in runs[label][obj])
            tot[label][0] += wall
            tot[label][1] += rate
            row.append((wall, rate))
        (a, ra), (b, rb) = row
        lines.append(
            f"| {obj} | {a * 1e3:.1f} | {b * 1e3:.1f} | {a / b:.2f} | {ra * 1e3:.0f} | {rb * 1e3:.0f} "
            f"| {ra / rb:.2f} |"
        )
    (a, ra), (b, rb) = tot["this"], tot["baseline"]
    lines.append(
        f"| all seven (sums of medians) | {a * 1e3:.1f} | {b * 1e3:.1f} | {a / b:.2f} | {ra * 1e3:.0f} "
        f"| {rb * 1e3:.0f} | {ra / rb:.2f} |"
    )
    a = statistics.median(w for w, _ in runs["this"]["__score__"])
    b = statistics.median(w for w, _ in runs["baseline"]["__score__"])
    n = len(PAPER_OBJECTS) * seeds
    sa = runs["this"]["__score__"][0][1]
    sb = runs["baseline"]["__score__"][0][1]
    lines += [
        "",
        f"One design score (`score_design`, paper design, {len(PAPER_OBJECTS)} objects x {seeds} trials, one "
        "worker), as each checkout runs it:",
        "",
        "| | this | baseline | ratio |",
        "|---|---|---|---|",
        f"| wall time of the score (s) | {a:.2f} | {b:.2f} | {a / b:.2f} |",
        f"| per trial of the score (ms) | {a / n * 1e3:.1f} | {b / n * 1e3:.1f} | {a / b:.2f} |",
        f"| score (eq. 11) | {sa:.3f} | {sb:.3f} | |",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    Path(out).write_text(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats of each trial (default 3)")
    ap.add_argument(
        "--out", default=None, help="table to write (default bench/results/sim.md or sim_vs_baseline.md)"
    )
    ap.add_argument("--baseline", default=None, help="root of another checkout to compare with, same run")
    ap.add_argument("--rounds", type=int, default=6, help="alternating rounds with --baseline (default 6)")
    ap.add_argument("--seeds", type=int, default=4, help="seeds per object with --baseline (default 4)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(args.seeds)
        return
    results = Path(__file__).parent / "results"
    if args.baseline:
        compare(args.baseline, args.rounds, args.seeds, args.out or str(results / "sim_vs_baseline.md"))
        return
    args.out = args.out or str(results / "sim.md")

    _warm()
    rows = []
    all_times = []
    for obj in PAPER_OBJECTS:
        times, steps, outcomes, lifts = [], [], [], []
        for seed in SEEDS:
            for _ in range(args.repeats):
                _, _, wt, n, outc, h = _one((obj, seed))
                times.append(wt)
            steps.append(n)
            outcomes.append(outc)
            lifts.append(h)
        all_times += times
        med = statistics.median(times)
        n_med = statistics.median(steps)
        rows.append((obj, n_med, med, n_med / med, ",".join(outcomes), statistics.mean(lifts)))

    jobs = [(o, s) for o in PAPER_OBJECTS for s in SEEDS]
    t0 = time.perf_counter()
    for j in jobs:
        _one(j)
    t1 = time.perf_counter() - t0
    with ProcessPoolExecutor(2) as ex:
        list(ex.map(_warm, range(2)))
        t0 = time.perf_counter()
        list(ex.map(_one, jobs))
        t2 = time.perf_counter() - t0

    lines = [
        "# Simulation benchmark (paper design, default protocol)",
        "",
        f"versions: {package_versions()}; {args.repeats} timed repeats x {len(SEEDS)} seeds per object",
        "",
        f"protocol: dt = {TrialProtocol().dt * 1e3:g} ms, {TrialProtocol().iterations} iterations, seeds "
        f"{SEEDS[0]}-{SEEDS[-1]}, design K_damp = {GripperDesign.paper_optimum().K_damp:g} N m s/rad. "
        "Wall times depend on the machine's load; run on an idle machine.",
        "",
        "| object | steps (median) | median wall / trial (ms) | steps/s | outcomes (seeds 0-3) "
        "| mean lift (mm) |",
        "|---|---|---|---|---|---|",
    ]
    for obj, n, med, sps, outc, h in rows:
        lines.append(f"| {obj} | {n:.0f} | {med * 1e3:.1f} | {sps:,.0f} | {outc} | {h * 1e3:.0f} |")
    lines += [
        "",
        f"median over all trials: {statistics.median(all_times) * 1e3:.1f} ms",
        "",
        "| processes | 28 trials wall (s) | trials/s | speed-up |",
        "|---|---|---|---|",
        f"| 1 | {t1:.2f} | {len(jobs) / t1:.1f} | 1.00 |",
        f"| 2 | {t2:.2f} | {len(jobs) / t2:.1f} | {t1 / t2:.2f} |",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
