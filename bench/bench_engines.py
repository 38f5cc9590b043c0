"""Benchmark: do Pymunk and MuJoCo agree on which designs are good? (issue 23, item 4)

Run ``python bench/bench_engines.py`` (options: ``--space N`` designs drawn from the design
space, ``--best N`` from the best of the committed ``converged2000`` study, ``--seeds S``
trials per object, ``--jobs J`` processes, ``--short`` for 5 designs and 1 seed). Every
design is scored on the paper's seven objects in each engine at its own default settings,
with the same seeds (the same disturbance draws), and once more in each engine at base
seed 1 (the noise floor: the engine against itself). Writes ``bench/results/engines.md``:
the Spearman rank correlation of the design scores (target >= 0.85), per object the rank
correlation of the mean lifts (every box >= 0.7) and the share of trials with the same
outcome (>= 85%), beside each engine's noise floor.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_convergence import _fits, study_best  # noqa: E402

from analysis.engines import engine_agreement  # noqa: E402
from planar_sim.engine import MujocoSettings  # noqa: E402
from planar_sim.objects import PAPER_OBJECTS  # noqa: E402
from planar_sim.trial import package_versions  # noqa: E402
from tendon_model.design import DESIGN_SPACE, GripperDesign  # noqa: E402


def _f(v: float, fmt: str = ".2f") -> str:
    return "n/a" if v != v else format(v, fmt)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--space", type=int, default=20)
    ap.add_argument("--best", type=int, default=20)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--short", action="store_true", help="5 designs (3 + 2), 1 seed")
    ap.add_argument("--study", default="converged2000")
    ap.add_argument("--storage", default="journal:studies/converged2000.journal.gz")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "engines.md"))
    args = ap.parse_args()
    if args.short:
        args.space, args.best, args.seeds = 3, 2, 1
    space = [
        d
        for d in (GripperDesign.from_vector(x) for x in DESIGN_SPACE.sample(4 * args.space, seed=11))
        if all(_fits(d, o) for o in PAPER_OBJECTS)
    ][: args.space]
    best = study_best(args.study, args.storage, args.best) if args.best else []
    designs = [GripperDesign.paper_optimum(), *space, *best]
    labels = ["paper"] + [f"space {i}" for i in range(len(space))] + [f"best {i}" for i in range(len(best))]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        cmp = engine_agreement(
            designs,
            PAPER_OBJECTS,
            trials=args.seeds,
            labels=labels,
            executor=pool,
            noise_seed=1,
            progress=True,
        )
    wall = time.perf_counter() - t0
    s = cmp.summary()
    b, nz = s["between"], s["noise"]

    def ok(flag: bool) -> str:
        return "meets" if flag else "**misses**"

    lines = [
        "# Two engines: Pymunk and MuJoCo on the same trials",
        "",
        f"versions: {package_versions('pymunk')} mujoco {package_versions('mujoco').get('mujoco')}",
        "",
        f"{len(designs)} designs (the paper's, {len(space)} from "
        f"`DESIGN_SPACE.sample({4 * args.space}, seed=11)` that open around every paper object, "
        f"{len(best)} best complete trials of study `{args.study}`) x 7 paper objects x {args.seeds} "
        "trials, base seed 0 in both engines (the same disturbance draws), each engine at its own "
        "defaults (Pymunk: the protocol's dt 0.5 ms, 2 substeps, 20 iterations; MuJoCo: "
        f"`{MujocoSettings()}`), and each engine again at base seed 1 for its noise floor. "
        f"{args.jobs} processes, {wall:.0f} s "
        f"({', '.join(f'{k} {v:.0f} s' for k, v in cmp.wall_time.items())}).",
        "",
        "| measure | Pymunk vs MuJoCo | Pymunk vs itself | MuJoCo vs itself | target | |",
        "|---|---|---|---|---|---|",
        f"| Spearman rank correlation of the design scores (eq. 11) | {_f(b['rank'])} "
        f"| {_f(nz['pymunk']['rank'])} | {_f(nz['mujoco']['rank'])} | >= {s['targets']['rank']} "
        f"| {ok(s['met']['rank'])} |",
        f"| trials with the same outcome | {b['outcomes']:.0%} | {nz['pymunk']['outcomes']:.0%} "
        f"| {nz['mujoco']['outcomes']:.0%} | >= {s['targets']['outcomes']:.0%} "
        f"| {ok(s['met']['outcomes'])} |",
        "",
        "Per object: rank correlation of the designs' mean lifts and share of equal outcomes (between the "
        "engines; each engine against itself in brackets), and the mean over designs of the mean lift (mm):",
        "",
        "| object | rank Pymunk vs MuJoCo | (Pymunk, MuJoCo) | same outcome | (Pymunk, MuJoCo) "
        "| mean lift Pymunk | mean lift MuJoCo | |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, v in b["per_object"].items():
        npm, nmj = nz["pymunk"]["per_object"][name], nz["mujoco"]["per_object"][name]
        target = ok(v["rank"] >= s["targets"]["boxes"]) if name.startswith("box") else ""
        lines.append(
            f"| {name} | {_f(v['rank'])} | ({_f(npm['rank'])}, {_f(nmj['rank'])}) | {v['outcomes']:.0%} "
            f"| ({npm['outcomes']:.0%}, {nmj['outcomes']:.0%}) | {1e3 * v['mean_pymunk']:.0f} "
            f"| {1e3 * v['mean_mujoco']:.0f} | {target} |"
        )
    lines += [
        "",
        "Per design (score eq. 11 in each engine; power grasps over the trials):",
        "",
        "| design | score Pymunk | score MuJoCo | power Pymunk | power MuJoCo | invalid Pymunk / MuJoCo |",
        "|---|---|---|---|---|---|",
    ]
    for i, lab in enumerate(labels):
        sp, sm = cmp.runs["pymunk"][i], cmp.runs["mujoco"][i]
        pp = sum(oc == "power" for o in sp.objects for oc in o.outcomes)
        pm = sum(oc == "power" for o in sm.objects for oc in o.outcomes)
        lines.append(
            f"| {lab} | {_f(sp.score)} | {_f(sm.score)} | {pp} | {pm} | {sp.n_invalid} / {sm.n_invalid} |"
        )
    out = Path(args.out)
    out.write_text("\n".join(lines) + "\n")
    out.with_suffix(".json").write_text(json.dumps({"labels": labels, "summary": s}, indent=1, default=str))
    print("\n".join(lines[:16]))


if __name__ == "__main__":
    main()
