"""Benchmark: are scores converged in the solver settings? Default protocol against its reference.

Run ``python bench/bench_convergence.py`` (options: ``--space N`` designs drawn from the
design space, ``--best N`` designs from the best of a study, ``--seeds S`` trials per
object, ``--jobs J`` processes, ``--set field=value`` to change the default protocol,
``--study NAME --storage URL`` to take the best designs from another study than the
committed ``ranges2000``, ``--study ''`` for the neighbourhood of the old ``paper2000``
optimum). Scores every design on the paper's seven objects at the default protocol and
at ``TrialProtocol.reference()`` (dt / 4, 5x the iterations) and writes
``bench/results/convergence.md``: the Spearman rank correlation of the design scores,
the share of (design, object) mean lifts that agree within 15% or 20 mm, the share of
trials with the same outcome (targets 0.9, 85%, 85%), per object and per design. Timings
are never asserted in tests.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from analysis.convergence import LIFT_MIN, OUTCOME_MIN, RANK_MIN, meets, solver_convergence
from planar_sim.objects import PAPER_OBJECTS, check_fits
from planar_sim.protocol import TrialProtocol
from planar_sim.trial import package_versions
from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.errors import CrawlergripError

_ROOT = Path(__file__).resolve().parents[1]
_OLD_SUMMARY = _ROOT / "studies" / "paper2000_summary.json"


def near_best(n: int, seed: int = 0, spread: float = 0.05) -> list[GripperDesign]:
    """``n`` designs around the committed study's best (:meth:`DesignSpace.around`)."""
    best = GripperDesign.from_mm(**json.loads(_OLD_SUMMARY.read_text())["best_params"])
    return [GripperDesign.from_vector(x) for x in DESIGN_SPACE.around(best, n, spread, seed)]


def study_best(name: str, storage: str, n: int) -> list[GripperDesign]:
    """The ``n`` best complete trials of a study, as designs."""
    import optuna

    from analysis.study import design_from_params, resolve_storage

    study = optuna.load_study(study_name=name, storage=resolve_storage(storage, name, create=False))
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    done.sort(key=lambda t: t.value, reverse=True)
    return [design_from_params(t.params) for t in done[:n]]


def _fits(design: GripperDesign, obj: str) -> bool:
    try:
        check_fits(design, obj)
    except CrawlergripError:
        return False
    return True


def _parse_set(items: list[str]) -> dict:
    base = TrialProtocol()
    out: dict = {}
    for it in items:
        k, v = it.split("=", 1)
        cur = getattr(base, k)
        out[k] = (v.lower() == "true") if isinstance(cur, bool) else type(cur)(v)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--space", type=int, default=20, help="designs drawn from the design space (default 20)")
    ap.add_argument("--best", type=int, default=20, help="designs from a study's best (default 20)")
    ap.add_argument("--seeds", type=int, default=4, help="trials per object (default 4)")
    ap.add_argument("--jobs", type=int, default=2, help="processes (default 2)")
    ap.add_argument(
        "--set", action="append", default=[], metavar="FIELD=VALUE", help="change a protocol field"
    )
    ap.add_argument(
        "--study",
        default="ranges2000",
        help="take the best designs from this study (default the committed ranges2000, run at the "
        "0.2.0 defaults of 10 iterations; '' for the neighbourhood of the old paper2000 optimum)",
    )
    ap.add_argument(
        "--storage", default="journal:studies/ranges2000.journal.gz", help="storage URL of --study"
    )
    ap.add_argument(
        "--noise-floor",
        type=int,
        default=None,
        metavar="SEED",
        help="compare the default with itself at base seed SEED instead of the reference (writes "
        "convergence_noise.md): how far the measures can go with this many seeds",
    )
    ap.add_argument("--out", default=None, help="table (default bench/results/convergence.md)")
    args = ap.parse_args()
    results = Path(__file__).parent / "results"
    args.out = args.out or str(
        results / ("convergence_noise.md" if args.noise_floor is not None else "convergence.md")
    )

    P = TrialProtocol().replace(**_parse_set(args.set))
    R = P if args.noise_floor is not None else P.reference()
    # designs whose open hand fits every paper object (run_trial refuses the others)
    space = [
        d
        for d in (GripperDesign.from_vector(x) for x in DESIGN_SPACE.sample(4 * args.space, seed=11))
        if all(_fits(d, o) for o in PAPER_OBJECTS)
    ][: args.space]
    if args.study:
        best = study_best(args.study, args.storage, args.best)
        best_from = f"the {args.best} best complete trials of study `{args.study}`"
    else:
        best = near_best(args.best)
        best_from = (
            f"the committed study's best (studies/paper2000_summary.json) and {args.best - 1} designs "
            "around it (normal steps of 0.05 in the unit design space), where a study's best designs lie"
        )
    designs = space + best
    labels = [f"space {i}" for i in range(len(space))] + [f"best {i}" for i in range(len(best))]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        res = solver_convergence(
            designs,
            PAPER_OBJECTS,
            trials=args.seeds,
            protocol=P,
            reference=R,
            labels=labels,
            executor=pool,
            progress=True,
            reference_seed=args.noise_floor,
        )
    wall = time.perf_counter() - t0
    s = res.summary()

    def ok(v: float, target: float) -> str:
        return "meets" if meets(v, target) else "**misses**"

    changed = ", ".join(args.set) or "none"
    title = (
        f"# Noise floor: the default protocol against itself at base seed {args.noise_floor}"
        if args.noise_floor is not None
        else "# Solver convergence: default protocol against its reference"
    )
    lines = [
        title,
        "",
        *(
            [
                "Both columns are the default protocol; the 'reference' column is scored with other "
                f"disturbance draws (base seed {args.noise_floor} instead of 0). The measures below are "
                "what the same settings reach against themselves with this many trials per object: no "
                "solver setting can be shown to agree better than this with the reference.",
                "",
            ]
            if args.noise_floor is not None
            else []
        ),
        f"versions: {package_versions()}",
        "",
        f"{len(designs)} designs ({len(space)} from `DESIGN_SPACE.sample({4 * args.space}, seed=11)`, the "
        "first that open around every paper object, "
        f"{len(best)} from "
        f"{best_from}) x 7 paper objects x {args.seeds} trials (seeds of `score_design`, base seed 0) at two "
        f"settings: default (dt = {P.dt * 1e3:g} ms, {P.iterations} iterations, changes: {changed}) and "
        f"reference (dt = {R.dt * 1e3:g} ms, {R.iterations} iterations, {R.substeps} substeps, the same "
        f"correction per second). {args.jobs} processes, {wall:.0f} s "
        f"(default {res.wall_time['default']:.0f} s, reference {res.wall_time['reference']:.0f} s).",
        "",
        "| measure | value | target | |",
        "|---|---|---|---|",
        f"| Spearman rank correlation of the design scores (eq. 11) | {s['rank_correlation']:.3f} "
        f"| >= {RANK_MIN} "
        f"| {ok(s['rank_correlation'], RANK_MIN)} |",
        f"| (design, object) mean lifts within 15% or 20 mm | {s['lift_agreement']:.1%} | >= {LIFT_MIN:.0%} "
        f"| {ok(s['lift_agreement'], LIFT_MIN)} |",
        f"| trials with the same outcome | {s['outcome_agreement']:.1%} | >= {OUTCOME_MIN:.0%} "
        f"| {ok(s['outcome_agreement'], OUTCOME_MIN)} |",
        f"| invalid trials, default / reference | {s['invalid_default']} / {s['invalid_reference']} | | |",
        "",
        "Per object:",
        "",
        "| object | mean lifts agreeing | same outcome |",
        "|---|---|---|",
    ]
    for name, (la, oa) in res.per_object_agreement().items():
        lines.append(f"| {name} | {la:.0%} | {oa:.0%} |")
    lines += [
        "",
        "Per design (score eq. 11 at both settings; power grasps over the 28 trials):",
        "",
        "| design | score default | score reference | ratio | power default | power reference |",
        "|---|---|---|---|---|---|",
    ]
    a, b = res.scores("default"), res.scores("reference")
    for i, lab in enumerate(labels):
        pa = sum(oc == "power" for o in res.default[i].objects for oc in o.outcomes)
        pb = sum(oc == "power" for o in res.reference[i].objects for oc in o.outcomes)
        ratio = a[i] / b[i] if math.isfinite(a[i]) and math.isfinite(b[i]) and b[i] > 0 else math.nan
        lines.append(f"| {lab} | {a[i]:.3f} | {b[i]:.3f} | {ratio:.2f} | {pa} | {pb} |")
    ratios = {
        group: [a[i] / b[i] for i, lab in enumerate(labels) if lab.startswith(group) and b[i] > 0]
        for group in ("space", "best")
    }
    lines += ["", "Design-score ratio default / reference (a systematic bias shows here):", ""]
    for group, r in ratios.items():
        r = sorted(x for x in r if math.isfinite(x))
        if r:
            span, med = f"{r[0]:.2f}-{r[-1]:.2f}", statistics.median(r)
            lines.append(f"- {group} designs: median {med:.2f}, range {span} ({len(r)} designs)")
    text = "\n".join(lines) + "\n"
    Path(args.out).write_text(text)
    Path(args.out).with_suffix(".json").write_text(json.dumps(s, indent=2) + "\n")
    print(text)


if __name__ == "__main__":
    main()
