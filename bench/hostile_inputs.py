"""Hostile and careless input to the ``crawlergrip`` command line: clean one-line answers, tracebacks, hangs.

Each case of issue 13 (design files, objects, optimize arguments and
outputs, journal and SQLite storages, resumable tables, secrets in storage
URLs; :mod:`hostile_cases.round1`) and of issue 27 (:mod:`hostile_cases.round2`: concurrent runs, workers,
inputs overwritten, the model cache, sizes, calibration data, Ctrl-C,
``CRAWLERGRIP_JIT``, design constants, messages, the Python API) runs
``python -m analysis ...`` (what ``crawlergrip`` runs; a few cases run a
short ``python -c`` driver around it: two racing runs, a refused fork, a
killed parent, Ctrl-C) as a subprocess in a scratch folder, with a timeout to detect hangs and an
address-space limit so that a file read whole cannot take the machine's
memory. A case is

- **clean** when it does what it should: an error case exits with status 2
  and one line ``crawlergrip: error: ...`` naming the problem (no secret,
  no file left behind when the case says so); an ok case exits 0;
- a **traceback** when Python printed one;
- a **hang** when it did not end within the timeout;
- **wrong** otherwise (e.g. exit 0 where an error was due, a secret
  printed, several lines, a study left behind).

Run ``python bench/hostile_inputs.py`` (this checkout) or
``python bench/hostile_inputs.py --repo OTHER_CHECKOUT`` (to compare);
the table goes to ``bench/results/hostile.md`` (``--out``) and to stdout.
The cases are cheap: one object, one or two trials, the analytic objective
where ``optimize`` has one.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # hostile_cases, also when loaded by path

from hostile_cases.common import (  # noqa: E402
    MEMORY_LIMIT,
    REPO,
    TABLE_I_MM,
    TIMEOUT_S,
    Case,
    Outcome,
    _env,
    _repo,
    _runner,
)
from hostile_cases.round1 import round1_cases  # noqa: E402
from hostile_cases.round2 import round2_cases  # noqa: E402

__all__ = [
    "Case",
    "Outcome",
    "REPO",
    "TIMEOUT_S",
    "MEMORY_LIMIT",
    "TABLE_I_MM",
    "cases",
    "round1_cases",
    "round2_cases",
    "run_case",
    "table",
    "main",
    "_env",
]


def cases() -> list[Case]:
    """Every hostile case: issue 13's in the order of its bullets, then issue 27's by item."""
    return round1_cases() + round2_cases()


def run_case(case: Case, repo: Path = REPO, timeout: float = TIMEOUT_S) -> Outcome:
    """Run one case in a fresh scratch folder and classify what happened."""
    _repo[0] = repo
    d = Path(tempfile.mkdtemp(prefix="hostile-"))
    try:
        run = _runner(repo, d, case)
        if case.setup is not None:
            case.setup(d, run)
        argv = [a.replace("{d}", str(d)) for a in case.argv]
        t0 = time.perf_counter()
        try:
            r = run(argv, timeout, main=True)
        except subprocess.TimeoutExpired:
            return Outcome(case, "hang", time.perf_counter() - t0, f"no answer within {timeout:g} s")
        dt = time.perf_counter() - t0
        text = r.stdout + r.stderr
        if "Traceback (most recent call last)" in r.stderr:
            last = [ln for ln in r.stderr.splitlines() if ln.strip()][-1]
            return Outcome(case, "traceback", dt, last.replace(str(d), "DIR")[:200])
        problems = []
        errors = [ln for ln in r.stderr.splitlines() if ln.startswith("crawlergrip: error:")]
        if case.expect == "error":
            if r.returncode != 2:
                problems.append(f"exit {r.returncode}, not 2")
            others = [ln for ln in r.stderr.splitlines() if ln.strip() and not ln.startswith("crawlergrip: ")]
            if len(errors) != 1 or others:
                problems.append(f"{len(errors)} error line(s) and {len(others)} other line(s) on stderr")
            for w in case.words:
                if errors and w not in errors[0]:
                    problems.append(f"the error does not say {w!r}")
        elif r.returncode != 0:
            problems.append(f"exit {r.returncode}: {r.stderr.strip()[-160:]}")
        for w in case.says:
            if w not in text:
                problems.append(f"the output does not say {w!r}")
        for s in case.secrets:
            if s in text:
                problems.append(f"printed the secret {s!r}")
        for name in case.absent:
            if (d / name).exists():
                problems.append(f"left {name} behind")
        if case.check is not None:
            why = case.check(d)
            if why:
                problems.append(why)
        detail = (
            errors[0][len("crawlergrip: error: ") :] if errors else (r.stdout.strip().splitlines() or [""])[0]
        )
        detail = ("; ".join(problems) or detail).replace(str(d), "DIR")
        return Outcome(case, "wrong" if problems else "clean", dt, detail[:200])
    finally:
        shutil.rmtree(d, ignore_errors=True)


def table(outcomes: list[Outcome]) -> str:
    """The markdown summary (per group and total) and the per-case list."""
    groups = list(dict.fromkeys(o.case.group for o in outcomes))
    kinds = ("clean", "traceback", "hang", "wrong")
    lines = ["| group | cases | handled cleanly | tracebacks | hangs | wrong |", "|---|---|---|---|---|---|"]
    for g in [*groups, "total"]:
        sel = [o for o in outcomes if g == "total" or o.case.group == g]
        n = {k: sum(o.kind == k for o in sel) for k in kinds}
        label = f"**{g}**" if g == "total" else g
        lines.append(
            f"| {label} | {len(sel)} | {n['clean']} | {n['traceback']} | {n['hang']} | {n['wrong']} |"
        )
    lines += ["", "DIR is the case's scratch folder.", ""]
    lines += ["| group | case | result | s | answer |", "|---|---|---|---|---|"]
    for o in outcomes:
        detail = o.detail.replace("|", "\\|")
        lines.append(f"| {o.case.group} | {o.case.name} | {o.kind} | {o.seconds:.1f} | {detail} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repo", type=Path, default=REPO, help="checkout to run (default: this one)")
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "hostile.md")
    ap.add_argument("--timeout", type=float, default=TIMEOUT_S, help="seconds before a case counts as a hang")
    ap.add_argument("-k", default=None, help="only cases whose name contains this text")
    ap.add_argument("-x", action="append", default=[], help="skip cases whose name contains this text")
    ap.add_argument("--round", type=int, choices=(1, 2), default=None, help="only the cases of one round")
    args = ap.parse_args(argv)
    pool = cases()
    n2 = len(round2_cases())
    if args.round is not None:
        pool = pool[: len(pool) - n2] if args.round == 1 else pool[len(pool) - n2 :]
    todo = [c for c in pool if (args.k is None or args.k in c.name) and not any(x in c.name for x in args.x)]
    outcomes = []
    for c in todo:
        o = run_case(c, args.repo.resolve(), args.timeout)
        print(f"{o.kind:<9} {o.seconds:5.1f} s  {c.group}: {c.name}: {o.detail}", file=sys.stderr)
        outcomes.append(o)
    text = f"# Hostile inputs ({args.repo.resolve().name})\n\nMade by `python bench/hostile_inputs.py`.\n\n"
    text += table(outcomes)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0 if all(o.kind == "clean" for o in outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
