"""Benchmark of Optuna studies on the simulator; writes ``bench/results/study.md``.

Measures Optuna trials per hour (each trial = one design scored over the
objects x trials per object, the paper's 7 x 4 = 28 simulations) with 1 and
with 2 local workers on a journal storage, over a short run, and projects
the paper's 2000-trial study from it (target: under 1 h on 2 cores; the paper
took 72 h on 8 cores). Also the storage overhead per trial with the analytic
stand-in objective (no simulation).

Run with ``python bench/bench_study.py [--trials 6] [--objects 7] [--trials-per-object 4]``.
Wall times depend on what else the machine runs: run it on an idle machine.

``--pruning N`` (issue 25) instead measures, in one run, two N-trial studies on
the paper's seven objects with the same seed and 2 workers: without pruning and
with the compiled loop off (the 0.3 defaults), and with the staged objective,
the successive-halving pruner and the compiled loop on; projects the 2000-trial
study from each, and re-scores the best of each at reference settings
(``rescore_study``: dt/4, 5x iterations, 16 trials per object, seed + 1). It writes
the section between the ``pruning`` markers of ``bench/results/study.md``, with
the machine's load (``uptime``) before and after each study. On a shared machine run
it as ``nice -n 5 python bench/bench_study.py --pruning 300``.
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


_BEGIN, _END = "<!-- pruning: begin -->", "<!-- pruning: end -->"


def _load() -> str:
    """The load averages (1, 5, 15 min) of ``uptime``, as text."""
    try:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "n/a"


def _one_study(label: str, name: str, kw: dict, n: int, tmp: Path, workers: int, seed: int) -> dict:
    """Run one N-trial study and re-score its best at reference settings; its row's numbers."""
    import optuna

    from analysis.study import open_study, rescore_study

    storage = f"journal:{tmp}/{name}.log"
    load0 = _load()
    t0 = time.perf_counter()
    s = optimize(name, storage, n_trials=n, workers=workers, seed=seed, **kw)
    wall = time.perf_counter() - t0
    load1 = _load()
    study = open_study(name, storage)
    trials = study.get_trials(deepcopy=False)
    reasons: dict[str, int] = {}
    for t in trials:
        if t.state == optuna.trial.TrialState.PRUNED:
            r = t.user_attrs.get("pruned_reason", "?")
            reasons[r] = reasons.get(r, 0) + 1
    cpu = sum(float(t.user_attrs.get("wall_time_s") or 0.0) for t in trials)
    t1 = time.perf_counter()
    res = rescore_study(study, top=1, workers=workers, progress=False)
    rescore_wall = time.perf_counter() - t1
    best = res.designs[0] if res.designs else None
    out = {
        "wall": wall,
        "cpu": cpu,
        "complete": s.n_complete,
        "pruned": s.n_pruned,
        "reasons": reasons,
        "best_value": s.best_value,
        "best_trial": s.best_trial,
        "reference": None if best is None else best.reference_score,
        "design": None if best is None else best.design_mm,
        "load": (load0, load1),
        "rescore_wall": rescore_wall,
    }
    print(
        f"{label}: {n} trials in {wall:.0f} s; best {s.best_value} (trial {s.best_trial}); reference "
        f"{out['reference']}; load {load0} -> {load1}",
        flush=True,
    )
    return out


def _table_row(label: str, r: dict, n: int) -> str:
    why = ", ".join(f"{k} {v}" for k, v in sorted(r["reasons"].items()))
    ref = "-" if r["reference"] is None else f"{r['reference']:.2f}"
    return (
        f"| {label} | {r['wall']:.0f} | {r['cpu']:.0f} | {r['complete']} | {r['pruned']} ({why}) | "
        f"{r['wall'] / n * PAPER_TRIALS / 60:.0f} | {r['best_value']:.2f} (trial {r['best_trial']}) "
        f"| {ref} | {r['load'][0]} -> {r['load'][1]} |"
    )


def extra_pruner(name: str, n: int, out: Path, workers: int = 2, seed: int = 0) -> None:
    """One more staged study with pruner ``name`` (and the compiled loop), measured in a later run and
    written below the main section, against its plain row (read from the file)."""
    from tendon_model.io import atomic_write_text

    _XBEGIN, _XEND = f"<!-- pruning extra {name}: begin -->", f"<!-- pruning extra {name}: end -->"
    if name == "sha:3:2":  # the first extra run wrote unnamed markers
        text0 = out.read_text()
        if "<!-- pruning extra: begin -->" in text0:
            _XBEGIN, _XEND = "<!-- pruning extra: begin -->", "<!-- pruning extra: end -->"
    tmp = Path(tempfile.mkdtemp(prefix="bench-study-prune-"))
    label = f"staged + {name} + jit (later run)"
    r = _one_study(label, name.replace(":", "_"), {"pruner": name, "jit": True}, n, tmp, workers, seed)
    text = out.read_text()
    plain = next(ln for ln in text.splitlines() if ln.startswith("| plain |"))
    cells = [c.strip() for c in plain.strip("|").split("|")]
    wall_a, ref_a = float(cells[1]), float(cells[7])
    lines = [
        _XBEGIN,
        f"### A gentler pruner: `--pruner {name}` (`nice -n 5 python bench/bench_study.py --pruning {n} "
        f"--extra-pruner {name}`, a later run)",
        "",
        "| study | wall (s) | trial wall times summed (s) | complete | pruned (reasons) "
        "| projected 2000 trials (min) | best (study settings) | best re-scored at reference "
        "| load before -> after |",
        "|---|---|---|---|---|---|---|---|---|",
        plain,
        _table_row(label, r, n),
        "",
        f"Against the plain row above (another run, so the load differs): {r['wall'] / wall_a:.2f} of its "
        f"wall time; best re-scored at reference {r['reference'] / ref_a:.2f} of its ({r['reference']:.2f} "
        "against "
        f"{ref_a:.2f}). Best design: "
        + ", ".join(f"{k} {v:.4g}" for k, v in (r["design"] or {}).items())
        + ".",
        "",
        _XEND,
        "",
    ]
    section = "\n".join(lines)
    if _XBEGIN in text and _XEND in text:
        text = text[: text.index(_XBEGIN)] + section + text[text.index(_XEND) + len(_XEND) + 1 :]
    else:
        text = text.rstrip("\n") + "\n\n" + section
    atomic_write_text(out, text)
    print(f"wrote {out}")


def pruning(n: int, out: Path, workers: int = 2, seed: int = 0) -> None:
    """Measure the staged, pruned study against the plain one (see the module notes)."""

    from tendon_model.io import atomic_write_text

    tmp = Path(tempfile.mkdtemp(prefix="bench-study-prune-"))
    runs = {}
    for label, name, kw in (
        ("plain", "plain", {"pruner": "none", "jit": False}),
        ("staged + sha + jit", "sha", {"pruner": "sha", "jit": True}),
    ):
        runs[label] = _one_study(label, name, kw, n, tmp, workers, seed)
    a, b = runs["plain"], runs["staged + sha + jit"]
    lines = [
        _BEGIN,
        "## Multi-fidelity study: staged objective, successive-halving pruner, compiled loop (issue 25)",
        "",
        f"`nice -n 5 python bench/bench_study.py --pruning {n}`: two {n}-trial studies in one run, "
        f"same seed ({seed}), {workers} workers, journal storage, TPE, the paper's seven objects x 4 "
        "trials, quasi-static pruning of infeasible designs in both. *plain*: the 0.3 defaults (no "
        "pruner, compiled loop off). *staged + sha + jit*: `--pruner sha` (trial 0 of each object, "
        "cheapest first, the partial eq. 11 reported after each; `SuccessiveHalvingPruner(min_resource=2, "
        "reduction_factor=3)`; then trials 1-3) and the compiled loop in every worker. Machine: "
        f"{platform.machine()}, {os.cpu_count()} CPUs, shared with other engineers' jobs; Python "
        + platform.python_version()
        + ", "
        + ", ".join(f"{k} {v}" for k, v in versions("optuna", "numba").items() if k != "python")
        + ".",
        "",
        "| study | wall (s) | trial wall times summed (s) | complete | pruned (reasons) "
        "| projected 2000 trials (min) "
        "| best (study settings) | best re-scored at reference | load before -> after (1, 5, 15 min) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, r in runs.items():
        why = ", ".join(f"{k} {v}" for k, v in sorted(r["reasons"].items()))
        ref = "-" if r["reference"] is None else f"{r['reference']:.2f}"
        lines.append(
            f"| {label} | {r['wall']:.0f} | {r['cpu']:.0f} | {r['complete']} | {r['pruned']} ({why}) | "
            f"{r['wall'] / n * PAPER_TRIALS / 60:.0f} | {r['best_value']:.2f} (trial {r['best_trial']}) "
            f"| {ref} | "
            f"{r['load'][0]} -> {r['load'][1]} |"
        )
    ratio = b["wall"] / a["wall"]
    rr = (b["reference"] / a["reference"]) if a["reference"] and b["reference"] else float("nan")
    lines += [
        "",
        f"Cost: the staged, pruned study took {ratio:.2f} of the plain study's wall time "
        f"({b['cpu'] / a['cpu']:.2f} of its summed trial wall times). Best design re-scored at reference "
        f"settings: {rr:.2f} of the plain study's ({b['reference']} against {a['reference']}). "
        f"Re-scoring took {a['rescore_wall']:.0f} s and {b['rescore_wall']:.0f} s.",
        "",
        "The 2000-trial projection scales each study's wall time by 2000 / "
        f"{n}; TPE prunes fewer infeasible designs once it has learned the feasible region, and the "
        "pruner's rungs fill with better designs, so a long study keeps more trials to the end than "
        "a short one: read the projection as a lower bound. Two workers make neither study "
        "reproducible trial for trial (their order depends on timing), so the two searches differ "
        "by more than the pruner.",
        "",
        "Best designs (mm convention):",
        "",
    ]
    for label, r in runs.items():
        if r["design"]:
            lines.append(f"- {label}: " + ", ".join(f"{k} {v:.4g}" for k, v in r["design"].items()))
    lines += ["", _END, ""]
    section = "\n".join(lines)
    text = out.read_text() if out.exists() else ""
    if _BEGIN in text and _END in text:
        text = text[: text.index(_BEGIN)] + section + text[text.index(_END) + len(_END) + 1 :]
    else:
        text = text.rstrip("\n") + "\n\n" + section
    atomic_write_text(out, text)
    print(f"wrote {out}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=6, help="Optuna trials per measurement (per worker count)")
    ap.add_argument("--objects", type=int, default=7, help="first N of the paper's seven objects")
    ap.add_argument("--trials-per-object", type=int, default=4)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "study.md"))
    ap.add_argument(
        "--pruning", type=int, default=0, metavar="N", help="the multi-fidelity measurement, N trials"
    )
    ap.add_argument("--extra-pruner", default=None, help="with --pruning: one more study with this pruner")
    a = ap.parse_args()
    if a.pruning and a.extra_pruner:
        extra_pruner(a.extra_pruner, a.pruning, Path(a.out))
        return
    if a.pruning:
        pruning(a.pruning, Path(a.out))
        return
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
