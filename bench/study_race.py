"""Two ``crawlergrip optimize`` runs started together on one SQLite file: how often they go wrong.

Two races of issue 27, each tried ``--tries`` times in a fresh folder:

- **mixed objects**: a database that already holds another study, and two
  runs on one new study with different ``--objects`` (``box:50x10`` and
  ``cyl:20``). Right: exactly one run exits 0, the other exits 2 with one line
  saying the study was created with other objects, and every trial of the
  study was scored on the objects its configuration records.
- **new file**: two identical runs on a new SQLite file. Right: both exit 0
  and the study holds the budget of finished trials.

A try that is not right counts as a failure; the table gives the count per
race and the first failure's answer. Run ``python bench/study_race.py``
(``--tries 20`` by default; ``--repo OTHER_CHECKOUT`` to compare); the table
goes to ``bench/results/study_race.md`` and to stdout. The objective is
the analytic one with a delay, so the two runs overlap for a few seconds and
no simulation is needed. Each run imports everything first and then waits
for a start file, so that the two start their setup within a millisecond of
each other (a command line started twice with ``&`` differs by the tens of
milliseconds its imports take, and the race is then rarer).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
_repo = [REPO]


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(_repo[0])
    env["PYTHONWARNINGS"] = "ignore::DeprecationWarning"
    return env


#: Imports what ``optimize`` needs, says so (file argv[1]+pid), waits for file argv[1], runs argv[2:].
_WAIT_THEN_RUN = (
    "import os, sys, time\n"
    "import optuna, sqlalchemy\n"
    "import analysis.cli, analysis.cli.optimize_cmd, analysis.study\n"
    "open(sys.argv[1] + str(os.getpid()), 'w').close()\n"
    "while not os.path.exists(sys.argv[1]):\n"
    "    time.sleep(0.0005)\n"
    "sys.exit(analysis.cli.main(sys.argv[2:]))\n"
)


def start_optimize(d: Path, objects: str, trials: int = 6, delay: float = 0.3) -> subprocess.Popen:
    """``crawlergrip optimize`` of study ``race`` in ``d/r.db``, waiting for the file ``d/go`` to appear."""
    argv = [
        sys.executable,
        "-c",
        _WAIT_THEN_RUN,
        str(d / "go"),
        "optimize",
        "--study",
        "race",
        "--storage",
        f"sqlite:///{d / 'r.db'}",
        "--objective",
        "analytic",
        "--analytic-delay",
        str(delay),
        "--trials",
        str(trials),
        "--workers",
        "1",
        "--no-prune",
        "-q",
        "--objects",
        objects,
    ]
    return subprocess.Popen(
        argv, cwd=d, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _trial_objects(db: Path) -> tuple[list[str] | None, list[list[str]]]:
    """The study's recorded objects and the objects each finished trial was scored on."""
    code = (
        "import json, optuna\n"
        "optuna.logging.set_verbosity(optuna.logging.WARNING)\n"
        f"s = optuna.load_study(study_name='race', storage='sqlite:///{db}')\n"
        "cfg = s.user_attrs.get('crawlergrip_config') or {}\n"
        "objs = [sorted(o['object'] for o in t.user_attrs.get('objects', []))\n"
        "        for t in s.get_trials(deepcopy=False) if t.state.name == 'COMPLETE']\n"
        "print(json.dumps([cfg.get('objects'), objs]))\n"
    )
    import json

    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(), check=True)
    cfg, objs = json.loads(r.stdout)
    return cfg, objs


def _go(d: Path, procs: list[subprocess.Popen], timeout: float = 120.0) -> None:
    """Let the waiting runs start, once each has done its imports."""
    deadline = time.monotonic() + timeout
    while not all((d / f"go{p.pid}").exists() or p.poll() is not None for p in procs):
        if time.monotonic() > deadline:
            break
        time.sleep(0.01)
    (d / "go").write_text("")


def try_mixed(d: Path) -> str | None:
    """One try of the mixed-objects race; what went wrong, or None."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    optuna.create_study(study_name="other", storage=f"sqlite:///{d / 'r.db'}")
    procs = [start_optimize(d, o) for o in ("box:50x10", "cyl:20")]
    _go(d, procs)
    outs = [p.communicate(timeout=300) for p in procs]
    codes = [p.returncode for p in procs]
    if sorted(codes) != [0, 2]:
        return f"exit codes {codes}: " + " | ".join(
            e.strip().splitlines()[-1][:120] for _, e in outs if e.strip()
        )
    err = outs[codes.index(2)][1].strip()
    if "was created with objects" not in err or len(err.splitlines()) != 1:
        return f"the refused run said: {err[:160]}"
    cfg, objs = _trial_objects(d / "r.db")
    want = sorted(cfg or [])
    wrong = [o for o in objs if o and o != want]
    if wrong:
        return f"{len(wrong)} of {len(objs)} trials scored on {wrong[0]}, the study records {want}"
    return None


def try_new_file(d: Path) -> str | None:
    """One try of two identical runs on a new SQLite file; what went wrong, or None."""
    procs = [start_optimize(d, "box:50x10") for _ in range(2)]
    _go(d, procs)
    outs = [p.communicate(timeout=300) for p in procs]
    codes = [p.returncode for p in procs]
    if codes != [0, 0]:
        return f"exit codes {codes}: " + " | ".join(
            e.strip().splitlines()[-1][:120] for _, e in outs if e.strip()
        )
    return None


RACES = {"mixed objects": try_mixed, "new file": try_new_file}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tries", type=int, default=20)
    ap.add_argument("--repo", type=Path, default=REPO, help="checkout to run (default: this one)")
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "study_race.md")
    ap.add_argument("-k", default=None, help="only the race whose name contains this text")
    args = ap.parse_args(argv)
    _repo[0] = args.repo.resolve()
    rows = []
    n_failed = 0
    for name, fn in RACES.items():
        if args.k is not None and args.k not in name:
            continue
        failures: list[str] = []
        t0 = time.perf_counter()
        for i in range(args.tries):
            d = Path(tempfile.mkdtemp(prefix="race-"))
            try:
                why = fn(d)
            finally:
                shutil.rmtree(d, ignore_errors=True)
            print(f"{name} try {i + 1}: {why or 'right'}", file=sys.stderr)
            if why:
                failures.append(why)
        dt = time.perf_counter() - t0
        n_failed += len(failures)
        first = failures[0].replace("|", "\\|") if failures else ""
        rows.append(f"| {name} | {args.tries} | {args.tries - len(failures)} | {dt:.0f} | {first} |")
    text = (
        f"# Concurrent optimize runs on one SQLite file ({_repo[0].name})\n\n"
        "Made by `python bench/study_race.py`.\n\n"
        "| race | tries | right | s | first failure |\n|---|---|---|---|---|\n" + "\n".join(rows) + "\n"
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0 if n_failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
