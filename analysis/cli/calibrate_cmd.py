"""``crawlergrip calibrate``: fit transmission-friction constants to measurements on a prototype.

``crawlergrip calibrate --design D --measurements M.csv --fit mu_t,F_sl --out fitted.toml [--json]``
reads the measurements (:func:`analysis.calibrate.read_measurements`), fits the
named constants by bounded least squares on the quasi-static model, prints the
estimates with standard errors, the correlation matrix and the residual of every
point, and writes the fitted design (a design file like any other).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from analysis.cli import add_design_argument, describe
from analysis.progress import add_quiet_argument, finished
from tendon_model.design import named_design

__all__ = ["register"]

_SHOW = {"N": (1.0, "N"), "rad": (57.29577951308232, "deg")}


def _run(args: argparse.Namespace) -> int:
    from analysis.calibrate import calibrate
    from analysis.cli._output import check_output_file

    if args.out:  # before the fit: a design file's suffix, not the input design or measurements
        check_output_file(
            args.out,
            "--out",
            suffixes=(".toml", ".json"),
            inputs={"--design": args.design, "--measurements": args.measurements},
        )
    design = named_design(args.design)
    t0 = time.perf_counter()
    if not args.quiet and sys.stderr.isatty():
        # least squares reports no iterations to count: a line says what runs (a few seconds)
        print(f"crawlergrip calibrate: fitting {args.fit} to {args.measurements} ...", file=sys.stderr)
    res = calibrate(design, args.measurements, args.fit)
    finished(
        "calibrate", f"{', '.join(res.names)} fitted to {len(res.measured)} points", time.perf_counter() - t0
    )
    if args.out:
        res.design.save(args.out)
    if args.json:
        out = res.to_dict()
        out["out"] = args.out
        print(json.dumps(out, indent=2))
        return 0
    print(f"calibration of {args.design} on {args.measurements}: {len(res.measured)} points")
    for n, v, s in zip(res.names, res.values, res.std_errors, strict=True):
        unit = {"mu_t": "", "F_sl": "N", "tau_f": "N m"}[n]
        print(f"  {n:<6} = {v:.5g} +- {s:.2g} {unit}")
    if len(res.names) > 1:
        print("correlation:")
        for n, row in zip(res.names, res.correlation, strict=True):
            print(f"  {n:<6} " + " ".join(f"{c:+.3f}" for c in row))
    print("points (measured, model, relative residual):")
    for r, m, e in zip(res.measurements.rows(), res.model, res.residual, strict=True):
        f, u = _SHOW[r["unit"]]
        where = f" width {r['width_m'] * 1e3:g} mm" if r["width_m"] == r["width_m"] else ""
        at = f" T_m {r['T_m_N']:g} N" if r["T_m_N"] == r["T_m_N"] else ""
        print(
            f"  {r['quantity']}{where}{at} {r['direction']}: {r['value'] * f:.4g} {u}, "
            f"model {m * f:.4g} {u}, {e * 100:+.2f} %"
        )
    print(f"rms relative residual {res.rms * 100:.2f} %")
    if args.out:
        print(f"fitted design written to {args.out}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``calibrate`` subcommand."""
    p = subparsers.add_parser(
        "calibrate", help="fit friction constants to prototype measurements", description=describe(__doc__)
    )
    add_design_argument(p, "the prototype's design")
    p.add_argument(
        "--measurements", required=True, metavar="CSV", help="CSV of measurements, units in the header"
    )
    p.add_argument("--fit", default="mu_t", help="constants to fit, comma-separated: mu_t,F_sl,tau_f")
    p.add_argument(
        "--out", metavar="FILE", help="write the fitted design here (.toml or .json, mm convention)"
    )
    p.add_argument("--json", action="store_true", help="print JSON (SI values)")
    add_quiet_argument(p)
    p.set_defaults(func=_run)
