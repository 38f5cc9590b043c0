"""Benchmark of scoring, batch evaluation and screening; writes ``bench/results/analysis.md``.

Measures:

1. the paper's design scored over the seven objects x 4 trials on 2 worker
   processes, wall time, with a fresh pool (what ``crawlergrip score`` costs)
   and on a pool already running (what a study pays per design);
2. batch throughput in trials per second on 1 and on 2 workers;
3. screening rate (statics metrics + rules + ranking) in designs per second.

Run with ``python bench/bench_analysis.py [--screen-n 100000] [--trials 4]``.
Wall times depend on what else the machine runs: run it on an idle machine.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from analysis._util import versions
from analysis.batch import make_pool, map_tasks
from analysis.scoring import _run_one, score_design, trial_seeds
from analysis.screening import screen
from tendon_model.design import GripperDesign

SEED = 0


def _warm(ex: cf.Executor, n: int) -> None:
    """Import and compile the model in every worker before timing."""
    d = GripperDesign.paper_optimum()
    list(ex.map(_warm_one, [d] * n))


def _warm_one(d: GripperDesign) -> None:
    import planar_sim.trial  # noqa: F401
    from tendon_model.compiled import scalar_model

    scalar_model(d)


def _stub_metrics(batch):
    """Constant metrics: isolates the cost of sampling, rules and ranking from the statics."""
    n = len(batch)
    one = np.ones(n)
    return {
        "grasp_force_min": 25 * one + batch.R_M,
        "grasp_force_flatness": 0.8 * one,
        "aperture_rest": 0.2 * one,
        "T_switch_b": batch.T_pt,
        "T_switch_c": batch.T_pt + batch.k_s * batch.x_max,
        "ejection_free_fraction": 0.9 * one,
        "draw_in_band_width": 10 * one,
    }


def _trials_per_second(workers: int, n_trials: int) -> float:
    from planar_sim.objects import PAPER_OBJECTS
    from planar_sim.protocol import TrialProtocol

    d = GripperDesign.paper_optimum()
    P = TrialProtocol()
    tasks = []
    for k in range(n_trials):
        i = k % len(PAPER_OBJECTS)
        s, rs = trial_seeds(SEED, i, k // len(PAPER_OBJECTS))
        tasks.append((None, d, PAPER_OBJECTS[i], P, s, None, rs))
    if workers == 1:
        _warm_one(d)
        t0 = time.perf_counter()
        list(map_tasks(_run_one, tasks, workers=1))
        return n_trials / (time.perf_counter() - t0)
    with make_pool(workers) as ex:
        _warm(ex, workers)
        t0 = time.perf_counter()
        list(map_tasks(_run_one, tasks, executor=ex))
        return n_trials / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=4, help="trials per object for the score")
    ap.add_argument("--batch-trials", type=int, default=56, help="trials for the throughput rows")
    ap.add_argument("--screen-n", type=int, default=100_000, help="designs to screen")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "analysis.md"))
    args = ap.parse_args(argv)
    rows: list[tuple[str, str]] = []
    d = GripperDesign.paper_optimum()

    t0 = time.perf_counter()
    s = score_design(d, trials=args.trials, seed=SEED, workers=2)
    cold = time.perf_counter() - t0
    n_tr = len(s.objects) * s.trials
    rows.append(
        (f"paper design scored, 7 objects x {args.trials} trials, 2 workers, fresh pool", f"{cold:.2f} s")
    )
    with make_pool(2) as ex:
        _warm(ex, 2)
        t0 = time.perf_counter()
        s2 = score_design(d, trials=args.trials, seed=SEED, executor=ex)
        warm = time.perf_counter() - t0
    rows.append(
        (f"paper design scored, 7 objects x {args.trials} trials, 2 workers, running pool", f"{warm:.2f} s")
    )
    same = s.to_dataframe().equals(s2.to_dataframe())
    rows.append(("same trial results on both pools", "yes" if same else "NO"))
    sv = s.score_valid_trials["score"]
    rows.append(
        (
            "paper design: score (eq. 11) / invalid trials",
            f"{s.score:.4f} / {s.n_invalid} of {n_tr} (valid-trials score {sv:.4f})",
        )
    )

    for w in (1, 2):
        tps = _trials_per_second(w, args.batch_trials)
        rows.append(
            (
                f"batch throughput, {args.batch_trials} paper-design trials, {w} worker(s)",
                f"{tps:.1f} trials/s",
            )
        )

    t0 = time.perf_counter()
    screen(args.screen_n, seed=SEED, metrics_fn=_stub_metrics)
    dt = time.perf_counter() - t0
    rows.append(
        (
            f"screening {args.screen_n} designs, sampling + rules + ranking only (stub metrics)",
            f"{dt:.2f} s = {args.screen_n / dt:,.0f} designs/s",
        )
    )
    try:
        screen(64, seed=SEED)  # compile and import outside the timing
        t0 = time.perf_counter()
        r = screen(args.screen_n, seed=SEED)
        dt = time.perf_counter() - t0
        rows.append(
            (
                f"screening {args.screen_n} designs (metrics + rules + ranking), 1 process",
                f"{dt:.2f} s = {args.screen_n / dt:,.0f} designs/s; feasible {int(r.feasible.sum())}",
            )
        )
        t0 = time.perf_counter()
        r2 = screen(args.screen_n, seed=SEED, workers=2)
        dt = time.perf_counter() - t0
        same = np.array_equal(r2.order, r.order)
        rows.append(
            (
                f"screening {args.screen_n} designs, 2 processes (chunks of 20,000)",
                f"{dt:.2f} s = {args.screen_n / dt:,.0f} designs/s; same ranking: {'yes' if same else 'NO'}",
            )
        )
    except ImportError as e:
        rows.append(("screening", f"not run: {e}"))

    v = versions()
    lines = [
        "# Analysis benchmark",
        "",
        f"Command: `python bench/bench_analysis.py --trials {args.trials} --batch-trials {args.batch_trials} "
        f"--screen-n {args.screen_n}`",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {v['python']}, "
        f"numpy {v['numpy']}, pymunk {v['pymunk']}; seed {SEED}.",
        "",
        "| what | result |",
        "|---|---|",
        *(f"| {a} | {b} |" for a, b in rows),
        "",
        "Timings include process start and the per-process model compile only in the 'fresh pool' row.",
        "",
    ]
    Path(args.out).write_text("\n".join(lines))
    print("\n".join(lines))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
