"""Benchmark: how often the simulator declares a trial invalid, near an optimum and across the space.

Run ``python bench/bench_robustness.py`` (options: ``--suite near|space|both``,
``--jobs J``, ``--set field=value`` to override protocol fields, ``--near-design
FILE`` for the optimum to look around). Two suites, each with its target:

- ``near``: 100 designs around a study's optimum (``DESIGN_SPACE.around``, steps
  of 0.05 of each range; default the best of the committed ``ranges2000`` study) on the two 10 mm
  boxes, seeds 0-3: 800 trials, target below 0.5% invalid. The thin boxes
  between the fingertips are where invalid trials were found.
- ``space``: 150 designs of ``DESIGN_SPACE.sample(150, seed=1)`` on the paper's
  seven objects, seed 0: 1050 trials, target below 0.1% invalid.

Prints and writes ``bench/results/robustness.md``: per suite the invalid rate,
the reasons (binned), the objects, the outcomes and the median trial wall
time. Timings are never asserted in tests.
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
from tendon_model.design import DESIGN_SPACE, GripperDesign, load_design
from tendon_model.errors import CrawlergripError

_ROOT = Path(__file__).resolve().parents[1]
#: suite -> (objects, seeds, target invalid share)
SUITES = {
    "near": (("box:50x10", "box:150x10"), 4, 0.005),
    "space": (tuple(PAPER_OBJECTS), 1, 0.001),
}

_PROTOCOL = TrialProtocol()


def _init(overrides: dict, nice: int) -> None:
    global _PROTOCOL
    if nice:
        os.nice(nice)
    _PROTOCOL = TrialProtocol().replace(**overrides)


def _one(job: tuple[int, tuple[float, ...], str, int]) -> tuple[int, str, int, str, str, float, float]:
    i, x, obj, seed = job
    try:
        r = run_trial(GripperDesign.from_vector(x), obj, _PROTOCOL, seed=seed)
    except CrawlergripError as e:  # the object does not fit in this design's open hand
        return i, obj, seed, "does not fit", str(e), 0.0, 0.0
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


def _suite_designs(suite: str, near_design: str | None) -> tuple[np.ndarray, str]:
    if suite == "space":
        return DESIGN_SPACE.sample(150, seed=1), "`DESIGN_SPACE.sample(150, seed=1)`"
    if near_design:
        best, where = load_design(near_design), f"`{Path(near_design).name}`"
    else:
        import json

        summary = _ROOT / "studies" / "ranges2000_summary.json"
        best = GripperDesign.from_mm(**json.loads(summary.read_text())["best_params"])
        where = "the best of studies/ranges2000_summary.json (trial 1590, which pinches the thin boxes)"
    return DESIGN_SPACE.around(best, 100, 0.05, seed=0), f"`DESIGN_SPACE.around(...)` of {where}"


def _run_suite(suite: str, args: argparse.Namespace, overrides: dict) -> tuple[list[str], float, float]:
    objects, seeds, target = SUITES[suite]
    X, source = _suite_designs(suite, args.near_design)
    jobs = [(i, tuple(map(float, x)), o, s) for i, x in enumerate(X) for o in objects for s in range(seeds)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs, initializer=_init, initargs=(overrides, args.nice)) as ex:
        res = list(ex.map(_one, jobs, chunksize=4))
    elapsed = time.perf_counter() - t0
    skipped = sum(r[3] == "does not fit" for r in res)
    res = [r for r in res if r[3] != "does not fit"]
    n = len(res)
    bad = [r for r in res if r[3] == "invalid"]
    reasons = Counter(_bin(r[4]) for r in bad)
    by_obj = Counter(r[1] for r in bad)
    outcomes = Counter(r[3] for r in res)
    walls = [r[6] for r in res]
    share = len(bad) / n
    verdict = "meets" if share < target else "**misses**"
    lines = [
        f"## Suite `{suite}`: {len(X)} designs ({source}) x {len(objects)} objects x seeds 0-{seeds - 1}",
        "",
        f"{n} trials, {args.jobs} processes, {elapsed:.0f} s. **invalid trials: {len(bad)} / {n} = "
        f"{100 * share:.2f}%** (target below {100 * target:g}%: {verdict}); designs with at least one: "
        f"{len({r[0] for r in bad})} / {len(X)}; {skipped} (design, object) pairs skipped because the "
        "object is wider than the design's open hand (run_trial refuses them)",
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
        *[f"| {o} | {by_obj.get(o, 0)} |" for o in objects],
        "",
        "| outcome | trials |",
        "|---|---|",
        *[f"| {k} | {v} |" for k, v in outcomes.most_common()],
        "",
    ]
    if bad:
        lines += ["Invalid trials (design index, object, seed, reason):", ""]
        lines += [f"- {r[0]} {r[1]} s{r[2]}: {r[4]}" for r in bad[:40]]
        lines.append("")
    return lines, share, target


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--suite", choices=["near", "space", "both"], default="both")
    ap.add_argument("--near-design", default=None, help="design file the near suite looks around")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--nice", type=int, default=5, help="niceness of the worker processes")
    ap.add_argument("--set", action="append", default=[], help="protocol override field=value")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "robustness.md"))
    args = ap.parse_args()
    overrides = _parse_set(args.set)
    P = TrialProtocol().replace(**overrides)
    lines = [
        "# Simulator robustness: invalid trials near an optimum and across the design space",
        "",
        f"versions: {package_versions()}",
        "",
        f"protocol dt = {P.dt * 1e3:g} ms, {P.iterations} iterations, contact correction "
        f"{P.contact_correction:g} per step, overrides {overrides or 'none'}.",
        "",
    ]
    for suite in ("near", "space") if args.suite == "both" else (args.suite,):
        more, _, _ = _run_suite(suite, args, overrides)
        lines += more
    text = "\n".join(lines)
    print(text)
    Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
