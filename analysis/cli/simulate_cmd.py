"""``crawlergrip simulate``: run one grasp trial and print (or save) its result."""

from __future__ import annotations

import argparse
import sys

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand."""
    p = subparsers.add_parser(
        "simulate",
        help="simulate one grasp trial (Pymunk)",
        description="Simulate one whole grasp trial: close with the tension ramp, hold, lift under "
                    "disturbance. Lengths in the output are in mm unless --json (SI).",
    )
    p.add_argument("--design", default="paper", help="'paper' or a design file (.toml/.json); default paper")
    p.add_argument("--object", dest="obj", default="box:50x10",
                   help="object spec: box:WxT, cyl:D or poly:x1,y1;x2,y2;... (mm); default box:50x10")
    p.add_argument("--seed", type=int, default=0, help="disturbance seed (default 0)")
    p.add_argument("--json", action="store_true", help="print the result as JSON (SI units)")
    p.add_argument("--traces", action="store_true", help="include the time series in the JSON")
    p.add_argument("--filmstrip", metavar="FILE", help="write a filmstrip image (PNG/PDF/SVG)")
    p.add_argument("--gif", metavar="FILE", help="write an animation (GIF; .mp4 needs ffmpeg)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the trial described by ``args``; returns the exit status."""
    from planar_sim.objects import parse_object
    from planar_sim.trial import run_trial
    from tendon_model.design import named_design

    design = named_design(args.design)
    obj = parse_object(args.obj)
    want_pictures = bool(args.filmstrip or args.gif)
    result = run_trial(design, obj, seed=args.seed, trace=want_pictures or args.traces)
    if args.json:
        print(result.to_json(traces=args.traces))
    else:
        print(result.summary())
        mt = ", ".join(f"{k} at {v:.3f} s" for k, v in sorted(result.mode_times.items())) or "none"
        print(f"mode switches: {mt}; {result.steps} steps of {result.dt * 1e3:g} ms in "
              f"{result.wall_time * 1e3:.0f} ms wall")
    if args.filmstrip:
        path = result.filmstrip(args.filmstrip)
        print(f"filmstrip written to {path}", file=sys.stderr)
    if args.gif:
        path = result.animate(args.gif)
        print(f"animation written to {path}", file=sys.stderr)
    return 0
