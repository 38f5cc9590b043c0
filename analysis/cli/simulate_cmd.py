"""``crawlergrip simulate``: run one grasp trial and print (or save) its result.

Output files are checked before the trial runs: the folders of ``--out``,
``--filmstrip`` and ``--gif`` must exist and be writable, and ``--gif`` must
end in ``.gif`` (Pillow) or ``.mp4`` (only when ``ffmpeg`` is on the PATH):
the file written is always exactly the one asked for.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from analysis.cli import add_design_argument, add_engine_argument, resolve_engine
from analysis.cli._output import check_output_file
from tendon_model.errors import CrawlergripError

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand."""
    p = subparsers.add_parser(
        "simulate",
        help="simulate one grasp trial (Pymunk or MuJoCo)",
        description="Simulate one whole grasp trial: close with the tension ramp, hold, lift under "
        "disturbance. Lengths in the output are in mm unless --json (SI).",
    )
    add_design_argument(p)
    p.add_argument(
        "--object",
        dest="obj",
        default="box:50x10",
        help="object spec: box:WxT, cyl:D or poly:x1,y1;x2,y2;... (mm); default box:50x10",
    )
    p.add_argument("--seed", type=int, default=0, help="disturbance seed (default 0)")
    add_engine_argument(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON (SI units)")
    p.add_argument("--out", metavar="FILE", help="also write the JSON result (SI units) to this file")
    p.add_argument("--traces", action="store_true", help="include the time series in the JSON")
    p.add_argument("--filmstrip", metavar="FILE", help="write a filmstrip image (PNG/PDF/SVG)")
    p.add_argument("--gif", metavar="FILE", help="write an animation (.gif; .mp4 needs ffmpeg)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the trial described by ``args``; returns the exit status."""
    from planar_sim.objects import check_fits
    from planar_sim.trial import run_trial
    from tendon_model.design import named_design

    check_outputs(args)
    engine = resolve_engine(args.engine)
    design = named_design(args.design)
    obj = check_fits(design, args.obj)  # parsed; an object wider than the open hand is refused
    want_pictures = bool(args.filmstrip or args.gif)
    kw = {} if engine.name == "pymunk" else {"engine": engine}  # the default engine is not passed on
    result = run_trial(design, obj, seed=args.seed, trace=want_pictures or args.traces, **kw)
    if args.out:
        result.to_json(args.out, traces=args.traces)
        print(f"result written to {args.out}", file=sys.stderr)
    if args.json:
        print(result.to_json(traces=args.traces))
    else:
        print(result.summary())
        mt = ", ".join(f"{k} at {v:.3f} s" for k, v in sorted(result.mode_times.items())) or "none"
        print(
            f"slider modes first reached: {mt} ({len(result.mode_switches)} mode changes); "
            f"{result.steps} steps of {result.dt * 1e3:g} ms ({result.engine}) in "
            f"{result.wall_time * 1e3:.0f} ms wall"
        )
    if args.filmstrip:
        path = result.filmstrip(args.filmstrip)
        print(f"filmstrip written to {path}", file=sys.stderr)
    if args.gif:
        path = result.animate(args.gif)
        if Path(path) != Path(args.gif):  # render fell back to another format: never leave that silent
            raise CrawlergripError(f"--gif: asked for {args.gif} but the animation was written to {path}")
        print(f"animation written to {path}", file=sys.stderr)
    return 0


#: Suffixes ``--gif`` accepts and what writes them.
GIF_SUFFIXES = (".gif", ".mp4")


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse unusable output paths before the trial runs.

    Raises
    ------
    CrawlergripError
        A missing or read-only folder, a folder given as a file, a
        ``--filmstrip`` suffix matplotlib cannot write, a ``--gif`` suffix
        other than .gif/.mp4, or .mp4 without ``ffmpeg`` on the PATH.
    """
    for flag, value in (("--out", args.out), ("--filmstrip", args.filmstrip), ("--gif", args.gif)):
        if value:
            check_output_file(value, flag, inputs={"--design": args.design})
    if args.filmstrip:
        from matplotlib.backend_bases import FigureCanvasBase

        kinds = FigureCanvasBase.get_supported_filetypes()
        suffix = Path(args.filmstrip).suffix
        if suffix[1:].lower() not in kinds:  # x.PNG is a PNG, as for statics --plot
            raise CrawlergripError(
                f"--filmstrip {args.filmstrip}: unknown image format "
                f"{suffix or '(no suffix)'!r}; use .png, .pdf or .svg"
            )
    if args.gif:
        suffix = Path(args.gif).suffix
        if suffix not in GIF_SUFFIXES:
            raise CrawlergripError(
                f"--gif {args.gif}: the animation is written as .gif or .mp4, not "
                f"{suffix or 'a file without suffix'!r}"
            )
        if suffix == ".mp4" and shutil.which("ffmpeg") is None:
            raise CrawlergripError(
                f"--gif {args.gif}: MP4 needs ffmpeg, which is not on the PATH; "
                "install ffmpeg or ask for a .gif"
            )
