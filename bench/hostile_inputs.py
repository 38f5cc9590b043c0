"""Hostile and careless input to the ``crawlergrip`` command line: clean one-line answers, tracebacks, hangs.

Each case of issue 13 (design files, objects, optimize arguments and
outputs, journal and SQLite storages, resumable tables, secrets in storage
URLs) runs ``python -m analysis ...`` (what ``crawlergrip`` runs) as a
subprocess in a scratch folder, with a timeout to detect hangs and an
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
import json
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TIMEOUT_S = 60.0
MEMORY_LIMIT = 6 << 30  # bytes of address space per command
TABLE_I_MM = dict(l_D=74, l_P=92, l_M=80, r_I=7, R_I=8, R_M=20, k_s=3.1, T_pt=24)


@dataclass
class Case:
    """One hostile input: a command (``{d}`` is the scratch folder), what must happen, and how to prepare."""

    group: str
    name: str
    argv: list[str]
    expect: str = "error"  # "error": exit 2 with one line; "ok": exit 0
    words: tuple[str, ...] = ()  # must appear in the error line
    secrets: tuple[str, ...] = ()  # must appear nowhere in the output
    absent: tuple[str, ...] = ()  # files (under {d}) that must not exist afterwards
    setup: Callable[[Path, Callable[..., subprocess.CompletedProcess]], None] | None = None
    check: Callable[[Path], str | None] | None = None  # returns what is wrong, or None


@dataclass
class Outcome:
    case: Case
    kind: str  # clean, traceback, hang, wrong
    seconds: float
    detail: str = ""
    extra: dict = field(default_factory=dict)


def _toml(d: dict) -> str:
    return "\n".join(f"{k} = {v}" for k, v in d.items()) + "\n"


def _write(name: str, content: str | bytes) -> Callable:
    def setup(d: Path, run) -> None:
        p = d / name
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content)

    return setup


def _fifo(name: str) -> Callable:
    return lambda d, run: os.mkfifo(d / name)


def _symlink(name: str, target: str) -> Callable:
    return lambda d, run: (d / name).symlink_to(target)


def _mkdir(name: str) -> Callable:
    return lambda d, run: (d / name).mkdir()


def _journal(name: str, damage: str) -> Callable:
    """A 3-trial journal study 'j'; its last record torn (``torn``), or torn and appended to (``fused``)."""

    def setup(d: Path, run) -> None:
        r = run(
            [
                "optimize",
                "--study",
                "j",
                "--storage",
                f"journal:{d / name}",
                "--trials",
                "3",
                "--objective",
                "analytic",
                "--no-prune",
            ]
        )
        if r.returncode != 0:
            raise RuntimeError(f"setup failed: {r.stderr}")
        p = d / name
        lines = p.read_bytes().splitlines(keepends=True)
        if damage == "torn":
            lines[-1] = lines[-1][: len(lines[-1]) // 2]
        else:
            lines[-2] = lines[-2][: len(lines[-2]) // 2] + lines[-1]
            del lines[-1]
        p.write_bytes(b"".join(lines))

    return setup


def _journal_reads(name: str) -> Callable:
    def check(d: Path) -> str | None:
        r = subprocess.run(
            [
                sys.executable,
                "-c",
                "import sys; from analysis.study import open_study; "
                f"print(len(open_study('j', 'journal:{d / name}').get_trials()))",
            ],
            capture_output=True,
            text=True,
            env=_env(_repo[0]),
            cwd=d,
            timeout=TIMEOUT_S,
        )
        return None if r.returncode == 0 else f"journal unreadable afterwards: {r.stderr.strip()[-200:]}"

    return check


def _unchanged(name: str, content: bytes) -> Callable:
    return lambda d: None if (d / name).read_bytes() == content else f"{name} was modified"


def _batch_table(name: str) -> Callable:
    """A resumable score table written with trials=2 (two rows, toy trials), to be resumed with --trials 1."""

    def setup(d: Path, run) -> None:
        code = (
            "import numpy as np\n"
            "from analysis.batch import evaluate_batch\n"
            "from analysis.scoring import ScoreFunction\n"
            "from tendon_model.design import DESIGN_SPACE\n"
            "from types import SimpleNamespace as NS\n"
            "def toy(design, obj, protocol=None, seed=0):\n"
            "    return NS(lift_height=design.l_D, outcome='pinch', invalid_reason=None)\n"
            "f = ScoreFunction(trials=2, seed=0, invalid='valid_trials', trial_fn=toy)\n"
            "X = DESIGN_SPACE.sample(2, seed=0)\n"
            f"evaluate_batch(f, X, workers=1, out={str(d / name)!r}, progress=False)\n"
        )
        r = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=_env(_repo[0]), cwd=d
        )
        if r.returncode != 0 or not (d / name).exists():
            raise RuntimeError(f"setup failed: {r.stderr[-300:]}")

    return setup


def _rows_unchanged(name: str) -> Callable:
    def check(d: Path) -> str | None:
        n = len((d / name).read_text().splitlines())
        return None if n == 3 else f"{name} has {n - 1} rows after the refused resume (2 before)"

    return check


def cases() -> list[Case]:
    """Every hostile case, in the order of the issue's bullets."""
    table = _toml(TABLE_I_MM)
    angles = [math.pi / 2 + 4 * math.pi * k / 5 for k in range(5)]
    pentagram = "poly:" + ";".join(f"{20 * math.cos(a):.4f},{20 * math.sin(a):.4f}" for a in angles)
    out = []
    g = "design files"
    for name, content, words in [
        ("n.toml", "design = 5\n", ("'design' as a table",)),
        ("l.json", json.dumps({"design": [1, 2]}), ("not a list",)),
        ("s.json", json.dumps({"design": "l_D = 74"}), ("not a string",)),
        ("z.json", json.dumps({"design": None}), ("not null",)),
        ("top.json", "null", ("not null",)),
        ("big.json", json.dumps({**TABLE_I_MM, "l_D": 10**400}), ("fits a float",)),
        ("big.toml", _toml({**TABLE_I_MM, "l_D": 10**400}), ("fits a float",)),
        ("deep.json", "[" * 100_000 + "]" * 100_000, ("nested too deeply",)),
        ("deep.toml", "a = " + "[" * 100_000 + "]" * 100_000, ("nested too deeply",)),
        ("digits.json", '{"l_D": ' + "9" * 5000 + "}", ("JSON",)),
        ("bool.toml", _toml({**TABLE_I_MM, "k_s": "true"}), ("k_s=True", "boolean")),
        ("str.json", json.dumps({**TABLE_I_MM, "l_M": "70"}), ("l_M='70'", "string")),
        ("null.json", json.dumps({**TABLE_I_MM, "l_M": None}), ("l_M=None", "null")),
        ("flag.json", json.dumps({**TABLE_I_MM, "literal_stopper": 1}), ("literal_stopper",)),
        ("utf.json", b"\xff\xfe{}", ("UTF-8",)),
        ("huge.json", b" " * 2_000_000, ("at most 1000000 bytes",)),
        ("nan.json", json.dumps({**TABLE_I_MM, "l_D": float("nan")}), ("finite",)),
        ("bad.toml", "l_D = = 3\n", ("TOML",)),
    ]:
        out.append(
            Case(
                g,
                f"design check {name}",
                ["design", "check", "{d}/" + name],
                words=words,
                setup=_write(name, content),
            )
        )
    out += [
        Case(
            g,
            "design show of a FIFO named x.json",
            ["design", "show", "--design", "{d}/x.json"],
            words=("regular file",),
            setup=_fifo("x.json"),
        ),
        Case(
            g,
            "statics --design /dev/zero as zero.json",
            ["statics", "--design", "{d}/zero.json"],
            words=("regular file",),
            setup=_symlink("zero.json", "/dev/zero"),
        ),
        Case(g, "--design /dev/zero", ["simulate", "--design", "/dev/zero"], words=("suffix",)),
        Case(
            g,
            "a folder named d.toml",
            ["design", "check", "{d}/d.toml"],
            words=("folder",),
            setup=_mkdir("d.toml"),
        ),
        Case(
            g,
            "a valid design file",
            ["design", "check", "{d}/ok.toml"],
            expect="ok",
            setup=_write("ok.toml", table),
        ),
    ]
    g = "objects"
    out += [
        Case(g, "pentagram polygon", ["simulate", "--object", pentagram], words=("cross",)),
        Case(
            g,
            "square wound twice",
            ["simulate", "--object", "poly:0,0;10,0;10,10;0,10;0,0;10,0;10,10;0,10"],
            words=("repeats",),
        ),
        Case(g, "bow tie", ["simulate", "--object", "poly:0,0;10,0;0,10;10,10"], words=("cross",)),
        Case(g, "near-zero area", ["simulate", "--object", "poly:0,0;1,0;1,1"], words=("mm^2",)),
        Case(
            g,
            "box:500x10 wider than the hand",
            ["simulate", "--object", "box:500x10"],
            words=("500 mm wide", "223.3 mm"),
        ),
        Case(
            g,
            "score cyl:300",
            ["score", "--objects", "cyl:300", "--trials", "1", "--workers", "1"],
            words=("300 mm wide",),
        ),
    ]
    g = "optimize arguments and outputs"
    opt = ["optimize", "--study", "o", "--storage", "sqlite:///{d}/o.db", "--trials", "2"]
    ana = [*opt, "--objective", "analytic", "--no-prune"]
    out += [
        Case(g, "--objects cyl:-3", [*opt, "--objects", "cyl:-3"], words=("> 0 mm",), absent=("o.db",)),
        Case(
            g,
            "--objects box:500x10",
            [*opt, "--objects", "box:500x10"],
            words=("search box",),
            absent=("o.db",),
        ),
        Case(
            g,
            "--warm-start outside the box",
            [*ana, "--warm-start", "{d}/ws.json"],
            words=("l_D",),
            absent=("o.db",),
            setup=_write("ws.json", json.dumps([{**TABLE_I_MM, "l_D": 500}])),
        ),
        Case(
            g,
            "--warm-start with a string",
            [*ana, "--warm-start", "{d}/ws.json"],
            words=("string",),
            absent=("o.db",),
            setup=_write("ws.json", json.dumps([{**TABLE_I_MM, "l_D": "74"}])),
        ),
        Case(
            g,
            "--warm-start missing",
            [*ana, "--warm-start", "{d}/none.json"],
            words=("not found",),
            absent=("o.db",),
        ),
        Case(g, "--heartbeat -5", [*opt, "--heartbeat", "-5"], words=("--heartbeat",), absent=("o.db",)),
        Case(
            g, "--stale-after -1", [*opt, "--stale-after", "-1"], words=("--stale-after",), absent=("o.db",)
        ),
        Case(
            g,
            "--analytic-delay nan",
            [*ana, "--analytic-delay", "nan"],
            words=("--analytic-delay",),
            absent=("o.db",),
        ),
        Case(
            g,
            "--workers 24 on this machine",
            [*ana, "--workers", "24"],
            words=("--oversubscribe",),
            absent=("o.db",),
        ),
        Case(g, "--timeout inf", [*ana, "--timeout", "inf"], words=("--timeout",), absent=("o.db",)),
        Case(
            g,
            "study name ../x without a storage",
            ["optimize", "--study", "../x", "--trials", "1"],
            words=("path separators",),
        ),
        Case(g, "a good analytic run", [*ana, "--objects", "box:50x10"], expect="ok"),
        Case(g, "statics --plot x.txt", ["statics", "--plot", "{d}/x.txt"], words=("image format",)),
        Case(
            g,
            "statics --plot in a missing folder",
            ["statics", "--plot", "{d}/no/x.png"],
            words=("does not exist",),
        ),
        Case(g, "sensitivity --plot s.xyz", ["sensitivity", "--plot", "{d}/s.xyz"], words=("image format",)),
        Case(
            g,
            "sensitivity --out s.json",
            ["sensitivity", "--method", "morris", "--target", "score", "--out", "{d}/s.json"],
            words=(".csv",),
        ),
        Case(
            g,
            "study show --plot onto a file",
            ["study", "show", "--study", "o", "--storage", "sqlite:///{d}/o.db", "--plot", "{d}/f"],
            words=("is a file",),
            setup=_write("f", ""),
        ),
        Case(
            g, "simulate --filmstrip x.xyz", ["simulate", "--filmstrip", "{d}/x.xyz"], words=("image format",)
        ),
        Case(
            g,
            "report --out onto a file",
            ["report", "--design", "paper", "--out", "{d}/f"],
            words=("is a file",),
            setup=_write("f", ""),
        ),
        Case(g, "screen --out x.txt", ["screen", "--samples", "8", "--out", "{d}/x.txt"], words=(".csv",)),
    ]
    g = "storages"
    out += [
        Case(
            g,
            "torn journal, resumed",
            [
                "optimize",
                "--study",
                "j",
                "--storage",
                "journal:{d}/t.log",
                "--trials",
                "5",
                "--objective",
                "analytic",
                "--no-prune",
            ],
            expect="ok",
            setup=_journal("t.log", "torn"),
            check=_journal_reads("t.log"),
        ),
        Case(
            g,
            "journal torn then appended to, resumed",
            [
                "optimize",
                "--study",
                "j",
                "--storage",
                "journal:{d}/f.log",
                "--trials",
                "5",
                "--objective",
                "analytic",
                "--no-prune",
            ],
            words=("f.log", "at byte"),
            setup=_journal("f.log", "fused"),
        ),
        Case(
            g,
            "journal torn then appended to, shown",
            ["study", "show", "--study", "j", "--storage", "journal:{d}/f.log", "--no-rescore"],
            words=("f.log", "at byte"),
            setup=_journal("f.log", "fused"),
        ),
        Case(
            g,
            "1-byte file as sqlite:///FILE",
            [*ana[:4], "sqlite:///{d}/one", *ana[5:]],
            words=("not an SQLite database",),
            setup=_write("one", "x"),
            check=_unchanged("one", b"x"),
        ),
        Case(
            g,
            "a folder as sqlite:///DIR",
            [*ana[:4], "sqlite:///{d}/dir", *ana[5:]],
            words=("dir",),
            setup=_mkdir("dir"),
        ),
        Case(
            g,
            "journal in a missing folder",
            [*ana[:4], "journal:{d}/no/j.log", *ana[5:]],
            words=("does not exist",),
        ),
        Case(
            g,
            "study show of a missing database",
            ["study", "show", "--study", "o", "--storage", "sqlite:///{d}/none.db"],
            words=("does not exist",),
        ),
    ]
    g = "resumable tables"
    out += [
        Case(
            g,
            "score table resumed with other settings",
            [
                "sensitivity",
                "--method",
                "morris",
                "--target",
                "score",
                "--samples",
                "2",
                "--trials",
                "1",
                "--workers",
                "1",
                "--out",
                "{d}/m.csv",
                "--no-progress",
            ],
            words=("other settings", "trials 2 -> 1"),
            setup=_batch_table("m.csv"),
            check=_rows_unchanged("m.csv"),
        ),
    ]
    g = "secrets"
    out += [
        Case(
            g,
            "?password= in a sqlite URL",
            [*ana[:4], "sqlite:///{d}/p.db?password=hunter2", *ana[5:]],
            expect="ok",
            secrets=("hunter2",),
        ),
        Case(
            g,
            "password with @ on a server that is down",
            [*ana[:4], "postgresql://crawler:p@ss@127.0.0.1:9/x", *ana[5:]],
            secrets=("p@ss", "ss@"),
        ),
        Case(
            g,
            "?password= on a server that is down",
            [*ana[:4], "postgresql://crawler@127.0.0.1:9/x?password=hunter2", *ana[5:]],
            secrets=("hunter2",),
        ),
        Case(
            g,
            "unknown driver with a password",
            ["study", "show", "--study", "o", "--storage", "nosuchdb://u:hunter2@localhost/x"],
            secrets=("hunter2",),
        ),
        Case(
            g,
            "report of a study on a server that is down",
            [
                "report",
                "--design",
                "best",
                "--study",
                "o",
                "--storage",
                "postgresql://u:hunter2@127.0.0.1:9/x",
                "--out",
                "{d}/r",
            ],
            secrets=("hunter2",),
        ),
        Case(
            g, "a storage that is not understood", [*ana[:4], "u:hunter2@db", *ana[5:]], secrets=("hunter2",)
        ),
    ]
    return out


_repo = [REPO]


def _env(repo: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    env["PYTHONPATH"] = str(repo)
    env["PYTHONWARNINGS"] = "ignore::DeprecationWarning"
    return env


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def _runner(repo: Path, cwd: Path) -> Callable[..., subprocess.CompletedProcess]:
    def run(argv: list[str], timeout: float = TIMEOUT_S) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", "analysis", *argv],
            cwd=cwd,
            env=_env(repo),
            capture_output=True,
            text=True,
            timeout=timeout,
            preexec_fn=_limit,
            stdin=subprocess.DEVNULL,
        )

    return run


def run_case(case: Case, repo: Path = REPO, timeout: float = TIMEOUT_S) -> Outcome:
    """Run one case in a fresh scratch folder and classify what happened."""
    _repo[0] = repo
    d = Path(tempfile.mkdtemp(prefix="hostile-"))
    try:
        run = _runner(repo, d)
        if case.setup is not None:
            case.setup(d, run)
        argv = [a.replace("{d}", str(d)) for a in case.argv]
        t0 = time.perf_counter()
        try:
            r = run(argv, timeout)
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
    args = ap.parse_args(argv)
    todo = [
        c for c in cases() if (args.k is None or args.k in c.name) and not any(x in c.name for x in args.x)
    ]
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
