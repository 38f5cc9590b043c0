"""``crawlergrip report``: write a design's self-contained HTML report and its PDF."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from analysis.cli import add_engine_argument, add_workers_argument, resolve_engine, resolve_workers
from analysis.progress import add_quiet_argument, finished, progress_flag

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``report`` subcommand."""
    p = subparsers.add_parser(
        "report",
        help="write a design report (one self-contained HTML file and a PDF)",
        description=(
            "Write OUT/report.html (self-contained: opens offline in any browser) and OUT/report.pdf for a "
            "design: parameters against the paper's bounds, moment arms, slider modes, free closing, grasp "
            "force, ejection map, crawler band, sensitivities, simulated trials and score, and optionally "
            "an optimization study."
        ),
    )
    p.add_argument(
        "--design",
        default="paper",
        metavar="paper|best|trial:N|FILE",
        help="a named design ('paper', the default), 'best' (the best design of --study), 'trial:N' "
        "(trial N of --study, e.g. one of its Pareto front) or a design file (.toml/.json, mm convention)",
    )
    p.add_argument("--out", required=True, type=Path, metavar="DIR", help="output directory")
    p.add_argument("--study", metavar="NAME", help="Optuna study to include (needs --storage)")
    p.add_argument("--storage", metavar="URL", help="Optuna storage URL, e.g. sqlite:///studies.db")
    p.add_argument(
        "--trials", type=int, default=4, metavar="M", help="simulated trials per object (default 4)"
    )
    p.add_argument("--seed", type=int, default=0, help="base seed of trials and samples (default 0)")
    add_engine_argument(p)
    add_workers_argument(p, "processes for the simulated trials")
    p.add_argument("--quick", action="store_true", help="small samples and one trial per object")
    p.add_argument(
        "--measurements",
        metavar="CSV",
        help="measurements on a prototype (the CSV of `crawlergrip calibrate`), shown against the model "
        "in the transmission-friction section",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print where the files went, the build time and each section's status as JSON",
    )
    add_quiet_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build the report; print where it went and any section that could not be built."""
    from analysis.cli._output import check_output_dir
    from analysis.report import build_report
    from tendon_model.design import named_design
    from tendon_model.errors import CrawlergripError

    t0 = time.perf_counter()
    workers = resolve_workers(args.workers)
    engine = resolve_engine(args.engine)
    check_output_dir(args.out, "--out")
    if args.design == "best":
        if not args.study:
            raise CrawlergripError(
                "--design best needs a study to take the best design from: give --study NAME "
                "(and --storage URL)"
            )
        from analysis.study import StudyRecord

        design = StudyRecord.load(args.study, args.storage, importance="none", n_boot=1).best_design()
        if design is None:
            raise CrawlergripError(f"--design best: study {args.study!r} has no complete trial yet")
        label = f"best of study {args.study}"
    elif args.design.startswith("trial:"):
        from analysis.study import StudyRecord
        from tendon_model.errors import ArgumentError

        if not args.study:
            raise CrawlergripError(
                f"--design {args.design} needs the study the trial belongs to: give --study NAME "
                "(and --storage URL)"
            )
        try:
            number = int(args.design.split(":", 1)[1])
        except ValueError:
            raise ArgumentError("--design", args.design, "trial:N needs a trial number N >= 0") from None
        if number < 0:
            raise ArgumentError("--design", args.design, "trial:N needs a trial number N >= 0")
        design = StudyRecord.load(args.study, args.storage, importance="none", n_boot=1).design_of(number)
        label = f"trial {number} of study {args.study}"
    else:
        design = named_design(args.design)
        label = args.design if args.design == "paper" else Path(args.design).name
    paths = build_report(
        design,
        args.out,
        study=args.study,
        storage=args.storage,
        trials=args.trials,
        seed=args.seed,
        quick=args.quick,
        label=label,
        workers=workers,
        progress=progress_flag(args),
        engine=engine,
        measurements=args.measurements,
    )
    degraded = {k: paths.notes.get(k, []) for k, st in paths.sections.items() if st == "degraded"}
    if args.json:
        body = {
            "html": str(paths.html),
            "pdf": str(paths.pdf),
            "seconds": paths.seconds,
            "complete": paths.complete,
            "sections": paths.sections,
            "section_seconds": paths.section_seconds,
            "notes": paths.notes,
        }
        print(json.dumps(body, indent=2))
    else:
        print(f"wrote {paths.html}")
        print(f"wrote {paths.pdf}")
        for key, notes in degraded.items():
            for n in notes:
                print(f"  section {key}: {n}")
    what = f"report of {label} in {args.out}" + (
        f" ({len(degraded)} section(s) incomplete)" if degraded else ""
    )
    finished("report", what, time.perf_counter() - t0)
    return 0
