"""Benchmark: how often the simulator declares a trial invalid across the design space.

Run ``python bench/bench_robustness.py`` (options: ``--designs N``, ``--seeds S``,
``--sample-seed K``, ``--jobs J``, ``--set field=value`` to override protocol
fields). Samples ``N`` designs with ``DESIGN_SPACE.sample(N, seed=K)``, runs
every paper object with seeds ``0..S-1`` and prints and writes
``bench/results/robustness.md``: the invalid rate, the reasons (binned), the
objects, the design features of the designs with an invalid trial against the
others, the outcomes, and the median trial wall time. Timings are never
asserted in tests.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from planar_sim.objects import PAPER_OBJECTS
from planar_sim.protocol import TrialProtocol
from planar_sim.trial import package_versions, run_trial
from tendon_model.design import DESIGN_SPACE, GripperDesign

_PROTOCOL = TrialProtocol()


def _init(overrides: dict, nice: int) -> None:
    global _PROTOCOL
    if nice:
        os.nice(nice)
    _PROTOCOL = TrialProtocol().replace(**overrides)


def _one(job: tuple[int, tuple[float, ...], str, int]) -> tuple[int, str, int, str, str, float, float]:
    i, x, obj, seed = job
    r = run_trial(GripperDesign.from_vector(x), obj, _PROTOCOL, seed=seed)
    return i, obj, seed, r.outcome, r.invalid_reason, r.lift_height, r.wall_time


def _bin(reason: str) -> str:
    """The reason without its numbers: ``MP1 joint separated by 5.3 mm (lift, t = 1.2 s)`` ->
    ``MP1 joint separated by # mm (lift)``."""
    return re.sub(r"(?<= )[-+]?\d[\d.]*(e[-+]?\d+)?", "#", re.sub(r", t = [^)]*", "", reason))


def _parse_set(items: list[str]) -> dict:
    out: dict = {}
    for it in items:
        k, v = it.split("=", 1)
        cur = getattr(TrialProtocol(), k)
        out[k] = (
            (v.lower() == "true")
            if isinstance(cur, bool)
            else type(cur)(float(v))
            if cur is not None
            else float(v)
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--designs", type=int, default=60)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--sample-seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--nice", type=int, default=5, help="niceness of the worker processes")
    ap.add_argument("--set", action="append", default=[], help="protocol override field=value")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "robustness.md"))
    args = ap.parse_args()
    overrides = _parse_set(args.set)

    X = DESIGN_SPACE.sample(args.designs, seed=args.sample_seed)
    jobs = [
        (i, tuple(map(float, x)), o, s)
        for i, x in enumerate(X)
        for o in PAPER_OBJECTS
        for s in range(args.seeds)
    ]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs, initializer=_init, initargs=(overrides, args.nice)) as ex:
        res = list(ex.map(_one, jobs, chunksize=4))
    elapsed = time.perf_counter() - t0

    n = len(res)
    bad = [r for r in res if r[3] == "invalid"]
    bad_designs = sorted({r[0] for r in bad})
    reasons = Counter(_bin(r[4]) for r in bad)
    by_obj = Counter(r[1] for r in bad)
    outcomes = Counter(r[3] for r in res)
    walls = [r[6] for r in res]
    P = TrialProtocol().replace(**overrides)

    lines = [
        "# Simulator robustness over the design space",
        "",
        f"versions: {package_versions()}",
        "",
        f"{args.designs} designs from `DESIGN_SPACE.sample({args.designs}, seed={args.sample_seed})` x "
        f"{len(PAPER_OBJECTS)} paper objects x seeds 0-{args.seeds - 1} = {n} trials; protocol dt = "
        f"{P.dt * 1e3:g} ms, {P.iterations} iterations, overrides {overrides or 'none'}; "
        f"{args.jobs} processes, {elapsed:.0f} s.",
        "",
        f"**invalid trials: {len(bad)} / {n} = {100 * len(bad) / n:.1f}%**; designs with at least one: "
        f"{len(bad_designs)} / {args.designs} = {100 * len(bad_designs) / args.designs:.0f}%",
        "",
        f"median trial wall time: {statistics.median(walls) * 1e3:.1f} ms (90th percentile "
        f"{np.percentile(walls, 90) * 1e3:.1f} ms; shared machine, upper bounds)",
        "",
        "| reason | trials |",
        "|---|---|",
        *[f"| {k} | {v} |" for k, v in reasons.most_common()],
        "",
        "| object | invalid trials |",
        "|---|---|",
        *[f"| {o} | {by_obj.get(o, 0)} |" for o in PAPER_OBJECTS],
        "",
        "| outcome | trials |",
        "|---|---|",
        *[f"| {k} | {v} |" for k, v in outcomes.most_common()],
        "",
    ]
    if bad_designs:
        mask = np.zeros(len(X), bool)
        mask[bad_designs] = True
        lines += [
            "Design features (median, SI) of designs with an invalid trial vs the rest:",
            "",
            "| parameter | with invalid | all valid |",
            "|---|---|---|",
        ]
        for j, name in enumerate(DESIGN_SPACE.names):
            rest = np.median(X[~mask, j]) if (~mask).any() else float("nan")
            lines.append(f"| {name} | {np.median(X[mask, j]):.4g} | {rest:.4g} |")
        lines += ["", "Invalid trials (design index, object, seed, reason):", ""]
        lines += [f"- {r[0]} {r[1]} s{r[2]}: {r[4]}" for r in bad[:60]]
        lines.append("")
    text = "\n".join(lines)
    print(text)
    Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
