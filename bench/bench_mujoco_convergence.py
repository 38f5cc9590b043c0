"""Benchmark: is the MuJoCo trial converged at its default settings? Defaults against their reference.

Run ``nice -n 5 python bench/bench_mujoco_convergence.py`` (options: ``--space N`` designs
drawn from the design space besides the paper design, ``--seeds S`` trials per object,
``--jobs J`` processes, ``--try FIELD=VALUE[,FIELD=VALUE]`` a candidate setting, compared
with the reference too; repeatable). Every design is simulated on the paper's seven
objects with ``engine="mujoco"`` at:

- its default :class:`~planar_sim.engine.MujocoSettings` (simulation seeds 0),
- ``MujocoSettings().reference()`` (a quarter of the step, five times the iterations,
  the same constraint time constants; seeds 0),
- the defaults again on other seeds (seeds 1): the noise floor, what the disturbance
  draws alone change,
- each ``--try`` candidate (seeds 0),
- and Pymunk at its default protocol (seeds 0), for the time per trial only.

Seeds are :func:`analysis.scoring.trial_seeds` of a base seed (0 or 1), the object's index
and the trial's, as ``score_design`` draws them. It writes ``bench/results/mujoco_convergence.md``:
per setting against the reference the Spearman rank correlation of the design scores (eq. 11,
``analysis.scoring.combine_scores`` of the per-object mean lifts), the share of (design,
object) mean lifts that agree (``analysis.convergence.lift_agrees``: within 15% or 20 mm),
the share of trials with the same outcome, the invalid trials and the CPU time per trial
(whole trials, no branched lifts); per object the mean lifts and their rank correlation over
the designs. Timings are CPU seconds of the worker process (``time.process_time``), so
another user's load on the machine changes them less than wall time would; they are never
asserted in tests.
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import spearmanr

from analysis.convergence import LIFT_MIN, OUTCOME_MIN, RANK_MIN, lift_agrees, meets
from analysis.scoring import combine_scores, trial_seeds
from planar_sim.engine import MujocoSettings, engine_settings
from planar_sim.objects import PAPER_OBJECTS, check_fits
from planar_sim.trial import package_versions, run_trials
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.errors import CrawlergripError
from tendon_model.io import atomic_write_text

_ROOT = Path(__file__).resolve().parents[1]
OUT = _ROOT / "bench" / "results" / "mujoco_convergence.md"


def designs(n_space: int, seed: int = 0) -> list[tuple[str, GripperDesign]]:
    """The paper design and the first ``n_space`` designs of ``DESIGN_SPACE.sample`` whose hand opens
    round every paper object (a design that cannot open to 150 mm has no trial of the wide boxes)."""
    out = [("paper", GripperDesign.paper_optimum())]
    n = 2 ** math.ceil(math.log2(4 * n_space + 8))  # Sobol points come in powers of two
    for i, x in enumerate(DESIGN_SPACE.sample(n, seed=seed)):
        d = GripperDesign.from_vector(x)
        try:
            for obj in PAPER_OBJECTS:
                check_fits(d, obj)
        except CrawlergripError:
            continue
        out.append((f"space {i}", d))
        if len(out) > n_space:
            break
    return out


def _task(args: tuple) -> dict[str, Any]:
    """One design on one object: ``n`` whole trials at one setting; their outcomes and CPU time."""
    key, design, oi, obj, engine, base, n = args
    seeds = [trial_seeds(base, oi, t)[0] for t in range(n)]
    t0 = time.process_time()
    rs = run_trials(design, obj, seeds=seeds, branch=False, engine=engine)
    cpu = time.process_time() - t0
    return {
        "key": key,
        "lifts": [r.lift_height for r in rs],
        "outcomes": [r.outcome for r in rs],
        "reasons": [r.invalid_reason for r in rs if r.invalid_reason],
        "cpu_per_trial": cpu / n,
    }


class Run:
    """The trials of one setting: per (design, object) the lifts and outcomes, and the CPU times."""

    def __init__(self, label: str, n_designs: int, n_objects: int) -> None:
        self.label = label
        self.lifts: list[list[list[float]]] = [[[] for _ in range(n_objects)] for _ in range(n_designs)]
        self.outcomes: list[list[list[str]]] = [[[] for _ in range(n_objects)] for _ in range(n_designs)]
        self.cpu: list[float] = []
        self.reasons: list[str] = []

    def mean_lifts(self) -> np.ndarray:
        """Per (design, object) the mean lift over the valid trials, m (invalid trials are never scored)."""
        out = np.zeros((len(self.lifts), len(self.lifts[0])))
        for i, row in enumerate(self.lifts):
            for j, hs in enumerate(row):
                ok = [h for h, o in zip(hs, self.outcomes[i][j], strict=True) if o != "invalid"]
                out[i, j] = float(np.mean(ok)) if ok else 0.0
        return out

    def scores(self) -> np.ndarray:
        """Eq. 11 of each design from its per-object mean lifts."""
        return np.array([combine_scores(row)["score"] for row in self.mean_lifts()])

    def flat_outcomes(self, j: int | None = None) -> list[str]:
        return [o for row in self.outcomes for k, os_ in enumerate(row) if j is None or k == j for o in os_]

    @property
    def invalid(self) -> int:
        return self.flat_outcomes().count("invalid")


def _rho(a: np.ndarray, b: np.ndarray) -> float:
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        return math.nan
    return float(spearmanr(a, b).statistic)


def compare(a: Run, ref: Run) -> dict[str, float]:
    """Rank correlation of the scores, share of agreeing mean lifts, share of equal outcomes."""
    ma, mr = a.mean_lifts(), ref.mean_lifts()
    agree = [lift_agrees(x, y) for x, y in zip(ma.ravel(), mr.ravel(), strict=True)]
    oa, orf = a.flat_outcomes(), ref.flat_outcomes()
    return {
        "rank": _rho(a.scores(), ref.scores()),
        "lift": sum(agree) / len(agree),
        "outcome": sum(x == y for x, y in zip(oa, orf, strict=True)) / len(oa),
    }


def _fmt(v: float, spec: str = ".3f") -> str:
    return "n/a" if not math.isfinite(v) else format(v, spec)


def _parse_try(text: str) -> dict[str, Any]:
    base = MujocoSettings()
    out: dict[str, Any] = {}
    for item in text.split(","):
        k, v = item.split("=", 1)
        k = k.strip()
        cur = getattr(base, k)
        if isinstance(cur, tuple):
            out[k] = tuple(float(x) for x in v.split(":"))
        elif isinstance(cur, str):
            out[k] = v
        else:
            out[k] = type(cur)(v)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--space", type=int, default=9, help="space designs besides the paper's (9)")
    ap.add_argument("--seeds", type=int, default=2, help="trials per object (2)")
    ap.add_argument("--jobs", type=int, default=2, help="processes (2)")
    ap.add_argument(
        "--try",
        dest="tries",
        action="append",
        default=[],
        metavar="FIELD=VALUE[,...]",
        help="a candidate MujocoSettings change (tuples as a:b:c), compared with the reference too",
    )
    ap.add_argument("--out", type=Path, default=OUT, help="the Markdown table to write")
    args = ap.parse_args()

    ds = designs(args.space)
    objs = list(PAPER_OBJECTS)
    default = MujocoSettings()
    reference = default.reference()
    settings: list[tuple[str, Any, int]] = [
        ("defaults", default, 0),
        ("reference", reference, 0),
        ("defaults, seeds 1", default, 1),
    ]
    for t in args.tries:
        settings.append((f"try {t}", default.replace(**_parse_try(t)), 0))
    settings.append(("pymunk defaults", engine_settings("pymunk"), 0))

    runs = {label: Run(label, len(ds), len(objs)) for label, _, _ in settings}
    tasks = []
    for label, s, base in settings:
        for i, (_, d) in enumerate(ds):
            for j, obj in enumerate(objs):
                tasks.append(((label, i, j), d, j, obj, s, base, args.seeds))
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for out in pool.map(_task, tasks, chunksize=1):
            label, i, j = out["key"]
            run = runs[label]
            run.lifts[i][j] = out["lifts"]
            run.outcomes[i][j] = out["outcomes"]
            run.cpu.append(out["cpu_per_trial"])
            run.reasons += out["reasons"]
    wall = time.perf_counter() - t0

    ref = runs["reference"]
    base0 = runs["defaults"]
    py_ms = statistics.median(runs["pymunk defaults"].cpu) * 1e3
    versions = ", ".join(f"{k} {v}" for k, v in {**package_versions("mujoco"), **package_versions()}.items())
    lines = [
        "# MuJoCo's own convergence: default settings against their reference",
        "",
        f"`nice -n 5 python bench/bench_mujoco_convergence.py {' '.join(sys.argv[1:])}`".replace(" `", "`"),
        "",
        f"{len(ds)} designs (the paper's and {len(ds) - 1} of `DESIGN_SPACE.sample(seed=0)` that open round "
        f"every object) x {len(objs)} paper objects x {args.seeds} seeds per setting; "
        f"{sum(len(r.cpu) for r in runs.values()) * args.seeds} trials in {wall:.0f} s wall on "
        f"{args.jobs} processes. {platform.processor() or platform.machine()}, Python "
        f"{platform.python_version()}; {versions}.",
        "",
        f"Defaults: `{default!r}`.",
        "",
        f"Reference: `{reference!r}`.",
        "",
        f"Targets (as Pymunk's, `analysis.convergence`): rank >= {RANK_MIN}, mean lifts agreeing >= "
        f"{LIFT_MIN:.0%}, outcomes >= {OUTCOME_MIN:.0%}.",
        "",
        "## Each setting against the reference",
        "",
        "| setting | rank of scores | mean lifts agree | same outcome | invalid | CPU ms/trial | x Pymunk |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, _, _ in settings:
        run = runs[label]
        ms = statistics.median(run.cpu) * 1e3
        if label in ("reference", "pymunk defaults"):
            cells = ["-", "-", "-"]
        else:
            c = compare(run, ref)
            ok = meets(c["rank"], RANK_MIN)
            rank = f"{_fmt(c['rank'])}{'' if ok else ' (below)'}"
            lift_ok = "" if meets(c["lift"], LIFT_MIN) else " (below)"
            outcome_ok = "" if meets(c["outcome"], OUTCOME_MIN) else " (below)"
            cells = [rank, f"{c['lift']:.1%}{lift_ok}", f"{c['outcome']:.1%}{outcome_ok}"]
        inv = str(run.invalid)
        lines.append(f"| {label} | {' | '.join(cells)} | {inv} | {ms:.0f} | {ms / py_ms:.2f} |")
    noise = compare(runs["defaults, seeds 1"], base0)
    lines += [
        "",
        f"Noise floor (defaults on seeds 1 against seeds 0): rank {_fmt(noise['rank'])}, mean lifts "
        f'{noise["lift"]:.1%}, outcomes {noise["outcome"]:.1%}. (The row "defaults, seeds 1" above '
        "is the same run against the reference on seeds 0.)",
        "",
        "## Per object: defaults against the reference",
        "",
        "| object | mean lift defaults (m) | reference (m) | rank over designs | same outcome | noise rank |",
        "|---|---|---|---|---|---|",
    ]
    md, mr, mn = base0.mean_lifts(), ref.mean_lifts(), runs["defaults, seeds 1"].mean_lifts()
    for j, obj in enumerate(objs):
        od, orf = base0.flat_outcomes(j), ref.flat_outcomes(j)
        same = sum(x == y for x, y in zip(od, orf, strict=True)) / len(od)
        rho, rho_noise = _fmt(_rho(md[:, j], mr[:, j]), ".2f"), _fmt(_rho(mn[:, j], md[:, j]), ".2f")
        means = f"{md[:, j].mean():.3f} | {mr[:, j].mean():.3f}"
        lines.append(f"| {obj} | {means} | {rho} | {same:.0%} | {rho_noise} |")
    lines += [
        "",
        "## Per design: eq. 11 scores",
        "",
        "| design | defaults | reference | defaults, seeds 1 | outcomes (defaults) |",
        "|---|---|---|---|---|",
    ]
    sd, sr, sn = base0.scores(), ref.scores(), runs["defaults, seeds 1"].scores()
    for i, (name, _) in enumerate(ds):
        kinds = [o for row in base0.outcomes[i] for o in row]
        counts = ", ".join(f"{k} {kinds.count(k)}" for k in sorted(set(kinds)))
        lines.append(f"| {name} | {sd[i]:.3f} | {sr[i]:.3f} | {sn[i]:.3f} | {counts} |")
    reasons = sorted({r for run in runs.values() for r in run.reasons})
    if reasons:
        lines += ["", "Invalid trials' reasons:", ""] + [f"- {r}" for r in reasons[:20]]
    atomic_write_text(args.out, "\n".join(lines) + "\n")
    print(f"wrote {args.out} ({wall:.0f} s)")


if __name__ == "__main__":
    main()
