"""Benchmark: the prototype's experiments (paper section V) in simulation, beside the paper's outcomes.

Run ``nice -n 5 python bench/bench_prototype.py``. For the paper's design and
the same design with a 6 mm tip it simulates every experiment of
:data:`planar_sim.objects.PROTOTYPE_EXPERIMENTS` at the default settings
(seeds 0-3, as ``crawlergrip score --objects prototype``) and at the
reference settings (``TrialProtocol().reference()``: dt/4, 100 iterations;
seeds 0-1), and the rubber sheet at the reference settings with 9-41
segments (its convergence in the segment count; at the default step a chain
finer than 21 segments is refused as too stiff).

Writes ``bench/results/prototype.md`` (atomically).
"""

from __future__ import annotations

import time
from pathlib import Path

from planar_sim.objects import PROTOTYPE_EXPERIMENTS
from planar_sim.protocol import TrialProtocol
from planar_sim.trial import package_versions, run_trials
from tendon_model.design import GripperDesign
from tendon_model.io import atomic_write_text

OUT = Path(__file__).resolve().parents[1] / "bench" / "results" / "prototype.md"


def _fmt(rs) -> str:
    return ", ".join(f"{r.outcome} {r.lift_height * 1e3:.0f}" for r in rs)


def main() -> None:
    t0 = time.perf_counter()
    paper = GripperDesign.paper_optimum()
    designs = {"paper (tip 8 mm)": paper, "paper, tip 6 mm": paper.replace(tip_radius=0.006)}
    P, R = TrialProtocol(), TrialProtocol().reference()
    lines = [
        "# The prototype's experiments in simulation",
        "",
        "`nice -n 5 python bench/bench_prototype.py`. Outcome and lift (mm) per trial; default settings "
        "seeds 0-3, reference settings (dt/4, 100 iterations) seeds 0-1.",
        "",
    ]
    for label, d in designs.items():
        lines += [
            f"## {label}",
            "",
            "| experiment | object | paper | default settings | reference settings |",
        ]
        lines += ["|---|---|---|---|---|"]
        for e in PROTOTYPE_EXPERIMENTS:
            a = run_trials(d, e.spec, P, seeds=(0, 1, 2, 3))
            b = run_trials(d, e.spec, R, seeds=(0, 1))
            lines.append(f"| {e.name} | `{e.spec}` | {e.paper_outcome} | {_fmt(a)} | {_fmt(b)} |")
        lines.append("")
    lines += ["## The rubber sheet's segment count (reference settings, seeds 0-1)", ""]
    lines += ["| segments | " + " | ".join(designs) + " |", "|---|" + "---|" * len(designs)]
    for n in (9, 15, 21, 31, 41):
        cells = [_fmt(run_trials(d, f"sheet:150x3/{n}@rubber", R, seeds=(0, 1))) for d in designs.values()]
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    lines += ["", f"({package_versions()['crawlergrip']}, {time.perf_counter() - t0:.0f} s)", ""]
    text = "\n".join(lines)
    atomic_write_text(OUT, text)
    print(text)


if __name__ == "__main__":
    main()
