"""Benchmark: the trial loop, plain and compiled, of this code against an earlier commit's, in one run.

Run ``python bench/bench_compiled_loop.py`` (``--rounds N``, default 5; ``--old REV``, default
``5482991``, the commit before the step had one source) in an environment with numba (the
``jit``, ``dev`` or ``bench`` extra), from a git checkout. Writes ``bench/results/compiled_loop.md``.

The earlier commit's tree is extracted (``git archive``) into a temporary directory. One worker
process runs each tree (this code and the old), each importing its own ``planar_sim``; they are
driven alternately, trial by trial: for the paper design on the seven paper objects (seed 0),
each round runs every object in the four variants (old and new, Python loop and compiled loop,
``planar_sim.jit.enable``), so a burst of load on the shared machine falls on all four alike.
Times are the CPU time of the worker and of the children it forked (``getrusage``), which other
processes on the machine disturb less than wall time. Reported per object: whether the
compiled trial is the Python loop's bit for bit and the new code's the old code's (every field
but ``wall_time``, traces included), how many steps ran compiled, the fastest and median times
and their ratios. Then one design score (7 objects x 4 trials, one worker, branched lifts)
in the four variants, alternating; and fresh processes of this code: numba's import and the
kernel's compilation with an empty cache and with the cache the first one left, against the
old code's, and the break-even of the compiled loop's start-up (how many trials pay it back,
against ``planar_sim.jit.PAYBACK_TRIALS``). Timings are never asserted in tests.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # this checkout's packages, whatever else is installed (its workers' too)

#: The worker: reads one JSON command per line, answers one JSON line. Runs in either tree.
_WORKER = r"""
import hashlib, json, resource, sys, time
import numpy as np
from planar_sim import jit, run_trial
from planar_sim.objects import PAPER_OBJECTS
from tendon_model.design import GripperDesign

design = GripperDesign.paper_optimum()


def cpu():
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def digest(r):
    d = r.to_dict()
    d.pop("wall_time", None)
    d.pop("versions", None)  # the crawlergrip version may differ between the trees; all else must not
    traces = {k: np.asarray(v).tolist() for k, v in (r.traces or {}).items()}
    d["traces"] = traces
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()


jit.enable(True)  # compile (or load) the kernel before any timing
for line in sys.stdin:
    cmd = json.loads(line)
    if cmd["op"] == "quit":
        break
    jit.enable(cmd["jit"])
    s0 = jit.stats["steps"]
    c0, w0 = cpu(), time.perf_counter()
    if cmd["op"] == "trial":
        r = run_trial(design, cmd["obj"], seed=0, trace=cmd.get("trace", False))
        out = {"steps": r.steps, "digest": digest(r) if cmd.get("trace") else ""}
    else:
        from analysis.scoring import score_design
        s = score_design(design, PAPER_OBJECTS, trials=4, seed=0)
        out = {"score": s.score}
    out.update(cpu=cpu() - c0, wall=time.perf_counter() - w0, compiled=jit.stats["steps"] - s0)
    print(json.dumps(out), flush=True)
"""

#: Under callgrind: warm up with one trial per object, then ``n`` more rounds (the instructions of those).
_COUNTED = (
    "import sys\n"
    "from planar_sim import run_trial\n"
    "from planar_sim.objects import PAPER_OBJECTS\n"
    "for _ in range(1 + int(sys.argv[1])):\n"
    "    for obj in PAPER_OBJECTS:\n"
    "        run_trial('paper', obj, seed=0)\n"
)

#: A fresh process: import, turn the compiled loop on (or not), two trials (seconds of each).
_FIRST = (
    "import time\n"
    "t0 = time.perf_counter()\n"
    "from planar_sim import jit, run_trial\n"
    "t1 = time.perf_counter()\n"
    "jit.enable({on})\n"
    "t2 = time.perf_counter()\n"
    "run_trial('paper', 'box:50x10', seed=0)\n"
    "t3 = time.perf_counter()\n"
    "run_trial('paper', 'box:50x10', seed=0)\n"
    "t4 = time.perf_counter()\n"
    "print(t1 - t0, t2 - t1, t3 - t2, t4 - t3)\n"
)


class Worker:
    """One tree's worker process."""

    def __init__(self, tree: Path, cache: str):
        env = {**os.environ, "PYTHONPATH": str(tree), "CRAWLERGRIP_CACHE_DIR": cache}
        env.pop("CRAWLERGRIP_JIT", None)
        self.p = subprocess.Popen(
            [sys.executable, "-c", _WORKER],
            cwd=tree,
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )

    def ask(self, **cmd: object) -> dict:
        assert self.p.stdin is not None and self.p.stdout is not None
        self.p.stdin.write(json.dumps(cmd) + "\n")
        self.p.stdin.flush()
        line = self.p.stdout.readline()
        if not line:
            raise RuntimeError(f"the worker died (exit {self.p.wait()})")
        return json.loads(line)

    def close(self) -> None:
        if self.p.stdin is not None:
            self.p.stdin.write(json.dumps({"op": "quit"}) + "\n")
            self.p.stdin.close()
        self.p.wait(timeout=60)


def _fresh(tree: Path, cache: str, on: bool = True) -> list[float]:
    env = {**os.environ, "PYTHONPATH": str(tree), "CRAWLERGRIP_CACHE_DIR": cache}
    env.pop("CRAWLERGRIP_JIT", None)
    code = _FIRST.format(on=on)
    r = subprocess.run(
        [sys.executable, "-c", code], cwd=tree, env=env, capture_output=True, text=True, check=True
    )
    return [float(x) for x in r.stdout.split()]


def _instructions(tree: Path, cache: str) -> float:
    """Instructions (callgrind) of one Python-loop trial of each paper object in ``tree``, summed.

    The difference between a process that runs the seven trials twice and one that runs them
    once (imports, model generation and warm-up cancel); deterministic with a fixed hash seed.
    """
    env = {**os.environ, "PYTHONPATH": str(tree), "CRAWLERGRIP_CACHE_DIR": cache, "PYTHONHASHSEED": "0"}
    env.pop("CRAWLERGRIP_JIT", None)
    # The model's generated code into the cache first: the counted processes must both read it.
    subprocess.run([sys.executable, "-c", _COUNTED, "0"], cwd=tree, env=env, capture_output=True, check=True)
    counts = []
    for n in (0, 1):
        cmd = [
            "valgrind",
            "--tool=callgrind",
            "--callgrind-out-file=/dev/null",
            sys.executable,
            "-c",
            _COUNTED,
        ]
        r = subprocess.run([*cmd, str(n)], cwd=tree, env=env, capture_output=True, text=True, check=True)
        counts.append(float(r.stderr.split("Collected :")[1].split()[0]))
    return counts[1] - counts[0]


def _versions() -> dict:
    from planar_sim.trial import package_versions

    v = package_versions()
    for name in ("numba", "llvmlite"):
        v[name] = __import__(name).__version__
    return v


def _ms(xs: list[float]) -> str:
    return f"{min(xs) * 1e3:.1f} / {statistics.median(xs) * 1e3:.1f}"


def _ratio(a: list[float], b: list[float]) -> tuple[float, float]:
    """a over b by the fastest and by the medians."""
    return min(a) / min(b), statistics.median(a) / statistics.median(b)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds (default 5)")
    ap.add_argument("--score-rounds", type=int, default=3, help="alternating design-score rounds (default 3)")
    ap.add_argument("--old", default="5482991", help="the earlier commit (default 5482991)")
    ap.add_argument("--out", default=str(REPO / "bench" / "results" / "compiled_loop.md"))
    ap.add_argument(
        "--callgrind",
        action="store_true",
        help="also count the Python loop's instructions per trial in both trees (valgrind; minutes)",
    )
    args = ap.parse_args()
    from planar_sim import jit
    from planar_sim.objects import PAPER_OBJECTS

    why = jit.available()
    if why:
        sys.exit(f"bench_compiled_loop.py: the compiled loop cannot run here: {why}")
    load0 = "{:.2f} / {:.2f} / {:.2f}".format(*os.getloadavg())
    with tempfile.TemporaryDirectory(prefix="crawlergrip-bench-") as tmp:
        old_tree = Path(tmp) / "old"
        old_tree.mkdir()
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", args.old], capture_output=True, check=True
        )
        subprocess.run(["tar", "-x", "-C", str(old_tree)], input=archive.stdout, check=True)
        rev = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
        )
        cold, warm_dir = str(Path(tmp) / "cache-cold"), str(Path(tmp) / "cache")
        # Fresh processes first (nothing else running): an empty numba cache, then the one it left.
        first_cold = _fresh(REPO, cold)
        first_warm = [_fresh(REPO, cold) for _ in range(3)]
        first_old = _fresh(old_tree, warm_dir)
        first_plain = _fresh(REPO, cold, on=False)
        counted = (
            {t: _instructions(tree, warm_dir) for t, tree in (("old", old_tree), ("new", REPO))}
            if args.callgrind
            else {}
        )
        workers = {"old": Worker(old_tree, warm_dir), "new": Worker(REPO, warm_dir)}
        try:
            objs = [str(o) for o in PAPER_OBJECTS]
            same, digests, steps = {}, {}, {}
            for obj in objs:  # the results, traces included, and the steps run compiled
                for tree, w in workers.items():
                    for on in (False, True):
                        r = w.ask(op="trial", obj=obj, jit=on, trace=True)
                        digests[tree, on, obj] = r["digest"]
                        steps[tree, on, obj] = (r["steps"], r["compiled"])
                same[obj] = (
                    digests["new", True, obj] == digests["new", False, obj],
                    digests["new", False, obj] == digests["old", False, obj],
                    digests["old", True, obj] == digests["old", False, obj],
                )
            times: dict = {(t, on, o): [] for t in workers for on in (False, True) for o in objs}
            for _ in range(args.rounds):
                for obj in objs:
                    for on in (False, True):
                        for tree in ("old", "new") if len(times["old", on, obj]) % 2 else ("new", "old"):
                            times[tree, on, obj].append(workers[tree].ask(op="trial", obj=obj, jit=on)["cpu"])
            scores: dict = {(t, on): [] for t in workers for on in (False, True)}
            score_values = set()
            for i in range(args.score_rounds):
                for on in (False, True):
                    for tree in ("old", "new") if i % 2 else ("new", "old"):
                        r = workers[tree].ask(op="score", jit=on)
                        scores[tree, on].append(r["cpu"])
                        score_values.add(round(r["score"], 12))
        finally:
            for w in workers.values():
                w.close()
    load1 = "{:.2f} / {:.2f} / {:.2f}".format(*os.getloadavg())
    text = _report(
        args, rev.stdout.strip(), (load0, load1), objs, same, steps, times, scores, score_values,
        (first_cold, first_warm, first_old, first_plain), counted,
    )  # fmt: skip
    Path(args.out).write_text(text)
    print(text)


def _report(args, rev, loads, objs, same, steps, times, scores, score_values, first, counted) -> str:  # noqa: ANN001
    first_cold, first_warm, first_old, first_plain = first
    yes = {True: "yes", False: "**no**"}
    keys = (("old", False), ("new", False), ("old", True), ("new", True))
    out = [
        "# The trial loop from one source, plain and compiled, against the code before (same run)",
        "",
        f"Measured {datetime.date.today().isoformat()} on {platform.machine()}, {os.cpu_count()} cores; "
        f"load average {loads[0]} at the start, {loads[1]} at the end. Versions: {_versions()}. "
        f"`python bench/bench_compiled_loop.py --rounds {args.rounds}`: this code (commit {rev}) against "
        f"`{args.old}` (the step written twice: the Python loop of `planar_sim.trial` and the hand-kept "
        "numba kernel `planar_sim._loop_kernel`); paper design, default protocol, seed 0. One worker "
        "process per tree, driven alternately trial by trial (each round every object in the four "
        "variants); times are the CPU time of the worker and of the children it forked. Only the "
        "ratios transfer between machines.",
        "",
        "## The same trials",
        "",
        "| object | compiled = Python loop, bit for bit | new = old, bit for bit | loop steps "
        "| steps compiled: new / old |",
        "|---|---|---|---|---|",
    ]
    for obj in objs:
        compiled_same, new_same, _ = same[obj]
        made = f"{steps['new', True, obj][1]} / {steps['old', True, obj][1]}"
        out.append(
            f"| {obj} | {yes[compiled_same]} | {yes[new_same]} | {steps['new', False, obj][0]} | {made} |"
        )
    out += [
        "",
        "Every field of the result but `wall_time` (and the package versions), traces included, compared "
        "through a hash. The old compiled loop made every `check_every`-th step, the hold's last and a "
        "capped lift's last in Python; the new one makes every step compiled.",
        "",
        "## Speed per trial (ms of CPU, fastest / median)",
        "",
        "| object | old Python loop | new Python loop | new / old | old compiled | new compiled "
        "| new / old | compiled speed-up, new |",
        "|---|---|---|---|---|---|---|---|",
    ]
    sums = dict.fromkeys(keys, 0.0)
    for obj in objs:
        t = {k: times[k[0], k[1], obj] for k in keys}
        for k in keys:
            sums[k] += min(t[k])
        rp, rc = _ratio(t["new", False], t["old", False]), _ratio(t["new", True], t["old", True])
        sp = _ratio(t["new", False], t["new", True])
        out.append(
            f"| {obj} | {_ms(t['old', False])} | {_ms(t['new', False])} | {rp[0]:.3f} / {rp[1]:.3f} "
            f"| {_ms(t['old', True])} | {_ms(t['new', True])} | {rc[0]:.3f} / {rc[1]:.3f} "
            f"| {sp[0]:.2f}x / {sp[1]:.2f}x |"
        )
    ms = {k: v * 1e3 for k, v in sums.items()}
    out.append(
        f"| all seven (sums of the fastest) | {ms['old', False]:.1f} | {ms['new', False]:.1f} "
        f"| {ms['new', False] / ms['old', False]:.3f} | {ms['old', True]:.1f} | {ms['new', True]:.1f} "
        f"| {ms['new', True] / ms['old', True]:.3f} | {ms['new', False] / ms['new', True]:.2f}x |"
    )
    saved = statistics.median(
        statistics.median(times["new", False, o]) - statistics.median(times["new", True, o]) for o in objs
    )
    sc = scores
    rp, rc = _ratio(sc["new", False], sc["old", False]), _ratio(sc["new", True], sc["old", True])
    sp = _ratio(sc["new", False], sc["new", True])

    def fm(k: tuple) -> str:
        return f"{min(sc[k]):.2f} / {statistics.median(sc[k]):.2f}"

    warm = min(w[1] for w in first_warm)
    agree = "the same in all four" if len(score_values) == 1 else "**they differ**"
    out += ["", "new / old below 1 is faster; each ratio by the fastest and by the medians."]
    if counted:
        out += [
            "",
            "Instructions of the Python loop (callgrind, `--callgrind`; the seven trials once, imports and "
            f"warm-up taken off, hash seed 0): old {counted['old'] / 1e6:.1f} M, "
            f"new {counted['new'] / 1e6:.1f} M, new / old **{counted['new'] / counted['old']:.4f}**: a count "
            "of the work done, which the load of the shared machine does not disturb.",
        ]
    out += [
        "",
        "## One design score",
        "",
        f"`score_design` (7 objects x 4 trials, one worker, branched lifts), {args.score_rounds} alternating "
        f"rounds, s of CPU fastest / median: the Python loop old {fm(('old', False))}, "
        f"new {fm(('new', False))} "
        f"(new / old {rp[0]:.3f} / {rp[1]:.3f}); compiled old {fm(('old', True))}, new {fm(('new', True))} "
        f"(new / old {rc[0]:.3f} / {rc[1]:.3f}); the new compiled loop **{sp[0]:.2f}x** the speed of the new "
        f"Python loop ({sp[1]:.2f}x by the medians). Scores {sorted(score_values)}: {agree}.",
        "",
        "## Start-up and break-even",
        "",
        f"A fresh process (`python -c`, box:50x10), wall seconds: importing planar_sim {first_cold[0]:.2f}; "
        f"`jit.enable(True)` (numba's import, the kernel's compilation) with an empty cache "
        f"**{first_cold[1]:.2f}** (it writes the kernel module and numba's compiled code to `<cache>/jit`), "
        f"then with that cache **{warm:.2f}** (the fastest of 3: numba's import and loading the compiled "
        f"code); the old code {first_old[1]:.2f}, in every process (it could not be cached). The first trial "
        f"compiled {first_cold[2]:.3f}, the second {first_cold[3]:.3f}; a first trial in the Python loop "
        f"{first_plain[2]:.3f}.",
        "",
        f"The compiled loop saves {saved * 1e3:.1f} ms per trial here (the median over the seven objects of "
        f"the difference of the medians). Its start-up is paid back after {warm / saved:.0f} trials "
        f"({warm / saved / 28:.1f} design scores of 28 trials) with the cache, and after "
        f"{first_cold[1] / saved:.0f} the first time on a machine (once per version of the code, numba and "
        "Python). `planar_sim.jit.auto` turns it on in a process about to run at least "
        f"`PAYBACK_TRIALS` = {_payback()} trials: study workers (a budget of many designs) and score "
        "batches with that many trials per process; a single `crawlergrip simulate` stays in Python.",
        "",
    ]
    return "\n".join(out)


def _payback() -> int:
    from planar_sim import jit

    return jit.PAYBACK_TRIALS


if __name__ == "__main__":
    main()
