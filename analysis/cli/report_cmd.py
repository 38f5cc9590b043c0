"""``crawlergrip report``: write a design's self-contained HTML report and its PDF."""

from __future__ import annotations

import argparse
from pathlib import Path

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
        required=True,
        metavar="paper|best|FILE",
        help="a named design ('paper'), 'best' (the best design of --study) or a design file "
        "(.toml/.json, mm convention)",
    )
    p.add_argument("--out", required=True, type=Path, metavar="DIR", help="output directory")
    p.add_argument("--study", metavar="NAME", help="Optuna study to include (needs --storage)")
    p.add_argument("--storage", metavar="URL", help="Optuna storage URL, e.g. sqlite:///studies.db")
    p.add_argument(
        "--trials", type=int, default=4, metavar="M", help="simulated trials per object (default 4)"
    )
    p.add_argument("--seed", type=int, default=0, help="base seed of trials and samples (default 0)")
    p.add_argument("--workers", type=int, default=None, help="processes for the trials (default 2)")
    p.add_argument("--quick", action="store_true", help="small samples and one trial per object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build the report; print where it went and any section that could not be built."""
    from analysis.report import build_report
    from tendon_model.design import named_design
    from tendon_model.errors import DesignError
    from tendon_model.io import check_output_dir

    check_output_dir(args.out, "--out")
    if args.design == "best":
        if not args.study:
            raise DesignError("design", "best", "requires --study NAME and --storage URL")
        from analysis.study_record import StudyRecord

        design = StudyRecord.load(args.study, args.storage, importance="none", n_boot=1).best_design()
        if design is None:
            raise DesignError("design", "best", f"study {args.study!r} has no complete trial yet")
        label = f"best of study {args.study}"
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
        workers=args.workers,
    )
    print(f"wrote {paths.html}")
    print(f"wrote {paths.pdf}")
    print(f"built in {paths.seconds:.1f} s")
    for key, status in paths.sections.items():
        if status == "degraded":
            for n in paths.notes.get(key, []):
                print(f"  section {key}: {n}")
    return 0
