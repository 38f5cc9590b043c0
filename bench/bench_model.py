"""Benchmark of the compiled hand model; writes ``bench/results/model.md``.

Measures: cold compile time of every compiled function per model variant
(fresh caches), NumPy throughput of ``actuation_torques`` and
``joint_torques`` over N designs x M states, CasADi build time, and the
per-call cost of the ``scalar_model`` fast path. Run with
``python bench/bench_model.py [--n 200 --m 500]``.
"""

from __future__ import annotations

import argparse
import platform
import time
import timeit
from pathlib import Path

import casadi
import numpy as np
import sympy

from tendon_model import compiled as cm
from tendon_model import symbolic as sym
from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign

SEED = 0


def _clear_caches() -> None:
    for f in (
        cm._exprs,
        cm._numpy_function,
        cm.casadi_functions,
        cm.scalar_model,
        sym.design_derivative_exprs,
        sym._virtual_work_actuation,
    ):
        f.cache_clear()


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200, help="designs")
    ap.add_argument("--m", type=int, default=500, help="states")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "model.md"))
    args = ap.parse_args(argv)
    rows: list[tuple[str, str]] = []

    for variant in [(False, False), (True, True)]:
        _clear_caches()
        t0 = time.perf_counter()
        for name in ("actuation_from_tensions", "actuation", "slider", "passive", "joint"):
            cm._numpy_function(*cm._key(name, sym.Variant(*variant)))
        t1 = time.perf_counter()
        _clear_caches()
        cm.casadi_functions(variant)
        t2 = time.perf_counter()
        rows.append((f"cold compile, 5 NumPy functions, variant {variant}", f"{t1 - t0:.2f} s"))
        rows.append((f"cold build, 5 CasADi functions, variant {variant}", f"{t2 - t1:.2f} s"))
    t0 = time.perf_counter()
    cm._numpy_function("design_derivatives", sym.DEFAULT_VARIANT)
    rows.append(("compile design_derivatives (19 params x 5)", f"{time.perf_counter() - t0:.2f} s"))

    rng = np.random.default_rng(SEED)
    B = DesignBatch.from_vectors(DESIGN_SPACE.sample(args.n, seed=SEED, method="random"))
    q = np.column_stack(
        [
            rng.uniform(0, 1.5, args.m),
            rng.uniform(0, 2.6, args.m),
            rng.uniform(0, 1.5, args.m),
            rng.uniform(0, 2.6, args.m),
            rng.uniform(-0.02, 0.02, args.m),
        ]
    )
    dq = rng.normal(size=(args.m, 4))
    T_m = rng.uniform(0, 100, args.m)
    nm = args.n * args.m
    for label, fn in [
        ("actuation_torques", lambda: cm.actuation_torques(B, q, T_m)),
        ("joint_torques", lambda: cm.joint_torques(B, q, dq, T_m)),
    ]:
        fn()
        reps = 5
        t = min(timeit.repeat(fn, number=1, repeat=reps))
        rows.append(
            (
                f"{label}, {args.n} designs x {args.m} states",
                f"{nm / t / 1e6:.2f} M evals/s ({t * 1e3:.0f} ms)",
            )
        )

    d = GripperDesign.paper_optimum()
    t0 = time.perf_counter()
    m = cm.scalar_model(d)
    rows.append(
        (
            "scalar_model build (one design, symbolic source cached)",
            f"{(time.perf_counter() - t0) * 1e3:.0f} ms",
        )
    )
    n = 200_000
    for label, fn in [
        ("scalar actuation()", lambda: m.actuation(0.3, 1.8, 0.2, 1.9, 40.0, 30.0)),
        ("scalar passive()", lambda: m.passive(0.3, 1.8, 0.2, 1.9, 0.1, -0.1, 0.2, 0.0)),
        ("scalar x_t()", lambda: m.x_t(0.2, 1.9, 0.001)),
        ("scalar slider()", lambda: m.slider(0.005)),
    ]:
        t = min(timeit.repeat(fn, number=n, repeat=3)) / n
        rows.append((label, f"{t * 1e6:.2f} us/call"))

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    lines = [
        "# Compiled model benchmark",
        "",
        f"seed {SEED}; python {platform.python_version()}, numpy {np.__version__}, "
        f"sympy {sympy.__version__}, casadi {casadi.__version__}; {platform.machine()} "
        f"({platform.processor() or 'cpu'}), single process.",
        "",
        "| what | result |",
        "|---|---|",
    ]
    lines += [f"| {a} | {b} |" for a, b in rows]
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
