"""Benchmark of the quasi-static model; writes ``bench/results/statics.md``.

Measures (one process, warm caches, best of ``--repeat``): ``design_metrics``
for N designs of the paper's space (Latin hypercube, seeded), one free-closing curve of
100 tensions for the paper design and for a design whose stopper releases
early (continuation path), a free ``mode_curve``, and ``parallel_grasp`` over
widths. Also tabulates the paper design's parallel grasp force over widths
10..150 mm at 100 N. Targets: 100,000 designs under 10 s, one curve under 50 ms.
Run with ``python bench/bench_statics.py [--n 100000]``.

``--baseline PATH`` instead times ``design_metrics`` for ``--n`` designs in this
checkout and in another one (e.g. ``git worktree add ../baseline <commit>``),
in child processes alternating ABAB (``--rounds`` each, CPU time of the call
after a warm-up; each child runs in its checkout's root with ``PYTHONPATH`` set
to it, and reports where it imported ``tendon_model`` from), checks that both
give the same metrics (every column: bit-identical entries, largest relative
difference, same NaN/inf pattern), and writes
``bench/results/statics_vs_baseline.md`` with the medians and their ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import casadi
import numpy as np
import scipy

from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign
from tendon_model.statics import design_metrics, free_closing, mode_curve, parallel_grasp

SEED = 0


def _best(f, repeat: int) -> tuple[float, float]:
    """Best wall time and best CPU time of this process over ``repeat`` calls, s."""
    wall, cpu = np.inf, np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        f()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return wall, cpu


def _fmt(t: tuple[float, float], unit: str = "ms") -> str:
    k = 1e3 if unit == "ms" else 1.0
    return f"{t[0] * k:.1f} {unit} wall, {t[1] * k:.1f} {unit} CPU"


_CHILD = """
import json, sys, time
import numpy as np
import tendon_model
from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign
from tendon_model.statics import design_metrics
design_metrics(GripperDesign.paper_optimum())
b = DesignBatch.from_vectors(DESIGN_SPACE.sample(int(sys.argv[1]), seed=0, method="lhs"))
c0 = time.process_time(); t0 = time.perf_counter()
m = design_metrics(b)
cpu, wall = time.process_time() - c0, time.perf_counter() - t0
if len(sys.argv) > 2:
    np.savez(sys.argv[2], **m.columns)
print(json.dumps({"cpu": cpu, "wall": wall, "module": tendon_model.__file__}))
"""


def _same_metrics(path_a: str, path_b: str) -> tuple[bool, str]:
    """Whether two saved metric sets agree (1e-9 relative, same NaN/inf pattern), and a summary."""
    a, b = np.load(path_a), np.load(path_b)
    if set(a.files) != set(b.files):
        return False, f"different columns: {sorted(set(a.files) ^ set(b.files))}"
    n_diff, worst, pattern = 0, 0.0, True
    for k in a.files:
        x, y = a[k].astype(float), b[k].astype(float)
        for test in (np.isnan, np.isposinf, np.isneginf):
            pattern &= bool(np.array_equal(test(x), test(y)))
        fin = np.isfinite(x) & np.isfinite(y)
        n_diff += int(np.sum(x[fin] != y[fin]))
        rel = np.abs(x[fin] - y[fin]) / np.maximum(np.abs(y[fin]), 1e-300)
        worst = max(worst, float(rel.max(initial=0.0)))
    same = pattern and worst <= 1e-9
    text = (
        f"{len(a.files)} columns; entries not bit-identical: {n_diff}; largest relative "
        f"difference {worst:.1e}; NaN/inf pattern {'identical' if pattern else 'DIFFERENT'}"
    )
    return same, text


def compare(baseline: str, n: int, rounds: int, out: str) -> None:
    """``design_metrics`` of ``n`` designs in this checkout and in ``baseline``, same run."""
    import shutil
    import tempfile

    runs: dict[str, list[dict]] = {"this": [], "baseline": []}
    roots = {"this": Path(__file__).resolve().parent.parent, "baseline": Path(baseline).resolve()}
    tmp = tempfile.mkdtemp(prefix="bench_statics_")
    saved = {k: str(Path(tmp) / f"{k}.npz") for k in roots}
    for r in range(rounds):
        for label in ("this", "baseline") if r % 2 == 0 else ("baseline", "this"):
            env = dict(os.environ)
            env["PYTHONPATH"] = str(roots[label])
            args = [sys.executable, "-c", _CHILD, str(n)] + ([saved[label]] if r == 0 else [])
            res = subprocess.run(args, env=env, cwd=roots[label], capture_output=True, text=True, check=True)
            child = json.loads(res.stdout.strip().splitlines()[-1])
            if not Path(child["module"]).resolve().is_relative_to(roots[label]):
                raise SystemExit(
                    f"{label} child imported tendon_model from {child['module']}, not {roots[label]}"
                )
            runs[label].append(child)
        print(f"round {r + 1}/{rounds} done", file=sys.stderr, flush=True)
    med = {
        k: (statistics.median(x["cpu"] for x in v), statistics.median(x["wall"] for x in v))
        for k, v in runs.items()
    }
    same, summary = _same_metrics(saved["this"], saved["baseline"])
    shutil.rmtree(tmp, ignore_errors=True)
    (ca, wa), (cb, wb) = med["this"], med["baseline"]
    lines = [
        "# design_metrics against a baseline checkout",
        "",
        f"`python bench/bench_statics.py --baseline {Path(baseline).name} --n {n} --rounds {rounds}`: "
        f"{n:,} designs (Latin hypercube of DESIGN_SPACE, seed 0), one process each, after a warm-up; "
        f"child processes alternating ABAB; medians of {rounds}. {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.2f} at the end. Only the ratio transfers between machines.",
        "",
        "| | this | baseline | speed-up |",
        "|---|---|---|---|",
        f"| CPU time (s) | {ca:.2f} | {cb:.2f} | {cb / ca:.2f}x |",
        f"| wall time (s) | {wa:.2f} | {wb:.2f} | {wb / wa:.2f}x |",
        "",
        f"Same metrics (every column within 1e-9 relative, same NaN/inf pattern): "
        f"{'yes' if same else 'NO'} ({summary}).",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    Path(out).write_text(text)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000, help="designs for design_metrics")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=None, help="table (default bench/results/statics.md)")
    ap.add_argument("--baseline", default=None, help="root of another checkout to compare with, same run")
    ap.add_argument("--rounds", type=int, default=4, help="alternating rounds with --baseline (default 4)")
    args = ap.parse_args(argv)
    results = Path(__file__).parent / "results"
    if args.baseline:
        compare(args.baseline, args.n, args.rounds, args.out or str(results / "statics_vs_baseline.md"))
        return
    args.out = args.out or str(results / "statics.md")

    paper = GripperDesign.paper_optimum()
    curling = GripperDesign.paper_optimum(R_I=0.012, r_I=0.004, R_M=0.010)
    design_metrics(paper)  # compile and warm caches
    free_closing(curling, [1.0, 10.0])
    batch = DesignBatch.from_vectors(DESIGN_SPACE.sample(args.n, seed=SEED, method="lhs"))
    T = np.linspace(0.0, 100.0, 100)
    rows: list[tuple[str, str]] = []

    t = _best(lambda: design_metrics(batch), max(1, args.repeat - 1))
    m = design_metrics(batch)
    rows.append(
        (
            f"design_metrics, {args.n:,} designs ({len(m.columns)} metrics)",
            f"{_fmt(t, 's')} ({args.n / t[1]:,.0f} designs per CPU s); converged {m['converged'].mean():.4f}",
        )
    )
    t = _best(lambda: free_closing(paper, T), args.repeat)
    rows.append(("free_closing, paper design, 100 tensions", _fmt(t)))
    t = _best(lambda: free_closing(curling, T), args.repeat)
    rows.append(("free_closing, stopper-releasing design (R_I 12, r_I 4, R_M 10 mm), 100 tensions", _fmt(t)))
    t = _best(lambda: mode_curve(paper, T), args.repeat)
    rows.append(("mode_curve (free crawler), paper design, 100 tensions", _fmt(t)))
    w = np.linspace(0.010, 0.150, 15)
    t = _best(lambda: parallel_grasp(paper, w, 100.0), args.repeat)
    rows.append(("parallel_grasp, paper design, 15 widths (free)", _fmt(t)))
    t = _best(lambda: parallel_grasp(paper, w, 100.0, crawler="blocked"), args.repeat)
    rows.append(("parallel_grasp, paper design, 15 widths (blocked, balanced pair)", _fmt(t)))

    free = parallel_grasp(paper, w, 100.0)
    blk = parallel_grasp(paper, w, 100.0, crawler="blocked")
    lines = [
        "# Statics benchmark",
        "",
        f"seed {SEED} (Latin-hypercube sample of DESIGN_SPACE); python {platform.python_version()}, "
        f"numpy {np.__version__}, "
        f"scipy {scipy.__version__}, casadi {casadi.__version__}; {platform.machine()}, "
        f"{os.cpu_count()} cores, single process; best of repeats.",
        "",
        "| what | result |",
        "|---|---|",
        *[f"| {a} | {b} |" for a, b in rows],
        "",
        "## Paper design: parallel grasp force at T_m = 100 N",
        "",
        "Both DPs on the stopper, contact at mid-DP. Free crawler: T_s = T_m, identical fingers.",
        "Blocked: belt held where free closing left it at contact; balanced pair (object free to slide).",
        "",
        "| width (mm) | free: force (N) | stopper holds | s_min (mm from IP) | blocked: finger 1 / finger 2 "
        "centred (N) | blocked: balanced (N) | offset (mm) | T_s (N) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i, wi in enumerate(w):
        bal = f"{blk.force[i]:.1f}" if blk.converged[i] else "no balance"
        off = f"{blk.offset[i] * 1e3:.1f}" if blk.converged[i] else "-"
        lines.append(
            f"| {wi * 1e3:.0f} | {free.force[i]:.2f} | {bool(free.stopper_holds[i])} | "
            f"{free.s_min1[i] * 1e3:.1f} | "
            f"{blk.force_finger1[i]:.1f} / {blk.force_finger2[i]:.1f} | "
            f"{bal} | {off} | {blk.T_s[i]:.1f} |"
        )
    lines += [
        "",
        f"Free crawler: min {free.force.min():.2f} N, max {free.force.max():.2f} N, "
        f"flatness {free.force.min() / free.force.max():.3f}. The prototype measured a flat force "
        "above 20 N (paper Fig. 7), with transmission friction this model does not have.",
        "",
    ]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
