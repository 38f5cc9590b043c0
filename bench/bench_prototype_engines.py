"""Benchmark: the prototype's experiments (paper section V) in both engines, beside the paper's outcomes.

Run ``nice -n 5 python bench/bench_prototype_engines.py [--design NAME=FILE ...]``. For the paper's
design, the same design with a 6 mm tip, and any design files given, it simulates every
experiment of :data:`planar_sim.objects.PROTOTYPE_EXPERIMENTS` in Pymunk and in MuJoCo, each at
its default settings, seeds 0-3 (the seeds of ``crawlergrip score --objects prototype``).
Writes ``bench/results/prototype_engines.md`` (atomically).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from planar_sim.objects import PROTOTYPE_EXPERIMENTS
from planar_sim.trial import package_versions, run_trials
from tendon_model.design import GripperDesign, named_design
from tendon_model.io import atomic_write_text

OUT = Path(__file__).resolve().parents[1] / "bench" / "results" / "prototype_engines.md"
ENGINES = ("pymunk", "mujoco")


def _fmt(rs) -> str:
    return ", ".join(f"{r.outcome} {r.lift_height * 1e3:.0f}" for r in rs)


def _matches(paper: str, rs) -> int:
    return sum(r.outcome == paper for r in rs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--design", action="append", default=[], metavar="NAME=FILE", help="another design")
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args()
    t0 = time.perf_counter()
    paper = GripperDesign.paper_optimum()
    designs = {"paper (tip 8 mm)": paper, "paper, tip 6 mm": paper.replace(tip_radius=0.006)}
    for item in args.design:
        name, _, path = item.partition("=")
        designs[name] = named_design(path)
    lines = [
        "# The prototype's experiments in both engines",
        "",
        "`nice -n 5 python bench/bench_prototype_engines.py"
        + "".join(f' --design "{d}"' for d in args.design)
        + "`. Outcome and lift (mm) of each trial, "
        "seeds 0-3, each engine at its default settings; 'as the prototype' counts the trials that end "
        "as the paper's prototype did.",
        "",
    ]
    for label, d in designs.items():
        lines += [
            f"## {label}",
            "",
            "| experiment | object | paper | Pymunk | MuJoCo | as the prototype (Pymunk, MuJoCo) |",
            "|---|---|---|---|---|---|",
        ]
        for e in PROTOTYPE_EXPERIMENTS:
            runs = {eng: run_trials(d, e.spec, seeds=(0, 1, 2, 3), engine=eng) for eng in ENGINES}
            same = ", ".join(f"{_matches(e.paper_outcome, runs[eng])}/4" for eng in ENGINES)
            cells = f"{_fmt(runs['pymunk'])} | {_fmt(runs['mujoco'])}"
            lines.append(f"| {e.name} | `{e.spec}` | {e.paper_outcome} | {cells} | {same} |")
        lines.append("")
    v = package_versions("mujoco")
    lines.append(
        f"({v.get('crawlergrip')}, pymunk {package_versions()['pymunk']}, mujoco {v.get('mujoco')}, "
        f"{time.perf_counter() - t0:.0f} s)"
    )
    atomic_write_text(args.out, "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
