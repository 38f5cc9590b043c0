"""Benchmark of Optuna studies on the simulator; writes ``bench/results/study.md``.

Measures Optuna trials per hour (each trial = one design scored over the
objects x trials per object, the paper's 7 x 4 = 28 simulations) with 1 and
with 2 local workers on a journal storage, over a short run, and projects
the paper's 2000-trial study from it (target: under 1 h on 2 cores; the paper
took 72 h on 8 cores). Also the storage overhead per trial with the analytic
stand-in objective (no simulation).

Run with ``python bench/bench_study.py [--trials 6] [--objects 7] [--trials-per-object 4]``.
Wall times depend on what else the machine runs: run it on an idle machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

from analysis._util import versions
from analysis.study import AnalyticObjective, optimize

PAPER_TRIALS = 2000
PAPER_HOURS = 72.0


def _run(name: str, storage: str, n: int, workers: int, **kw) -> tuple[float, object]:
    t0 = time.perf_counter()
    s = optimize(name, storage, n_trials=n, workers=workers, seed=0, **kw)
    return time.perf_counter() - t0, s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=6, help="Optuna trials per measurement (per worker count)")
    ap.add_argument("--objects", type=int, default=7, help="first N of the paper's seven objects")
    ap.add_argument("--trials-per-object", type=int, default=4)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "study.md"))
    a = ap.parse_args()
    from planar_sim import PAPER_OBJECTS

    objects = list(PAPER_OBJECTS)[: a.objects]
    sims = len(objects) * a.trials_per_object
    tmp = Path(tempfile.mkdtemp(prefix="bench-study-"))
    rows = []
    for workers in (1, 2):
        n = a.trials * workers
        wall, s = _run(
            f"b{workers}",
            f"journal:{tmp}/b{workers}.log",
            n,
            workers,
            objects=objects,
            trials_per_object=a.trials_per_object,
        )
        per_h = n / wall * 3600
        rows.append((workers, n, wall, per_h, s.n_complete, s.n_pruned))
        print(
            f"{workers} worker(s): {n} trials in {wall:.1f} s -> {per_h:.0f} trials/h "
            f"({s.n_complete} complete, {s.n_pruned} pruned)"
        )
    wall_a, _ = _run(
        "ovh", f"journal:{tmp}/ovh.log", 50, 1, objective=AnalyticObjective(), prune_infeasible=False
    )
    wall_s, _ = _run(
        "ovh", f"sqlite:///{tmp}/ovh.db", 50, 1, objective=AnalyticObjective(), prune_infeasible=False
    )
    lines = [
        "# Study benchmark (bench/bench_study.py)",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs. Python "
        + platform.python_version()
        + ", "
        + ", ".join(f"{k} {v}" for k, v in versions("optuna", "SQLAlchemy").items() if k != "python")
        + ".",
        "",
        f"One Optuna trial = one design scored over {len(objects)} objects x {a.trials_per_object} "
        f"simulated trials = {sims} simulations; TPE sampler, seed 0, journal storage, quasi-static "
        "pruning as in `optimize` defaults (pruned trials are cheap and count towards the budget).",
        "",
        "| workers | Optuna trials | wall (s) | trials/h | complete | pruned | projected 2000 trials (h) |",
        "|---|---|---|---|---|---|---|",
    ]
    for w, n, wall, per_h, nc, npr in rows:
        lines.append(f"| {w} | {n} | {wall:.1f} | {per_h:.0f} | {nc} | {npr} | {PAPER_TRIALS / per_h:.2f} |")
    lines += [
        "",
        f"Paper: {PAPER_TRIALS} trials in {PAPER_HOURS:.0f} h on 8 cores = "
        f"{PAPER_TRIALS / PAPER_HOURS:.0f} trials/h. Target here: 2000 trials in under 1 h on 2 cores.",
        "",
        f"Storage overhead (analytic objective, no simulation, 50 trials, 1 worker): journal "
        f"{1e3 * wall_a / 50:.0f} ms/trial, SQLite {1e3 * wall_s / 50:.0f} ms/trial (includes the TPE "
        "sampler's own cost).",
        "",
        "The projection assumes the pruned fraction stays as in the short run; TPE prunes less once it",
        "has learned the feasible region, so a long run is somewhat slower per trial than projected.",
        "",
    ]
    Path(a.out).write_text("\n".join(lines))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
