"""Hostile and careless input to the ``crawlergrip`` command line: clean one-line answers, tracebacks, hangs.

Each case of issue 13 (design files, objects, optimize arguments and
outputs, journal and SQLite storages, resumable tables, secrets in storage
URLs) and of issue 27 (:func:`round2_cases`: concurrent runs, workers,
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
    python: str | None = None  # run ``python -c python ARGV`` instead of ``python -m analysis ARGV``
    env: dict[str, str] | None = None  # added to the environment ({d}: the scratch folder)
    says: tuple[str, ...] = ()  # must appear in the output of an ok case
    file_limit: int | None = None  # RLIMIT_FSIZE of the command, bytes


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
    return out + round2_cases()


# -- issue 27: the second round ------------------------------------------------------------

#: Runs one try of a race of bench/study_race.py in the scratch folder argv[1]; exit 0 when right.
_RACE = (
    "import importlib.util, os, sys\n"
    "from pathlib import Path\n"
    "spec = importlib.util.spec_from_file_location('study_race', sys.argv[1] + '/bench/study_race.py')\n"
    "m = importlib.util.module_from_spec(spec); sys.modules['study_race'] = m; spec.loader.exec_module(m)\n"
    "m._repo[0] = Path(os.environ['PYTHONPATH'])  # the checkout under test\n"
    "why = m.RACES[sys.argv[3]](Path(sys.argv[2]))\n"
    "print(why or 'right'); sys.exit(1 if why else 0)\n"
)

#: Runs ``analysis`` argv[1:] with os.fork refusing every call after the first (EAGAIN, as under
#: ``ulimit -u``, which root ignores); then checks that the worker that did start is gone.
_FORK_FAILS = (
    "import errno, os, sys, time\n"
    "real = os.fork; started = []\n"
    "def fork():\n"
    "    if started: raise BlockingIOError(errno.EAGAIN, 'Resource temporarily unavailable')\n"
    "    pid = real(); started.append(pid) if pid else None; return pid\n"
    "os.fork = fork\n"
    "from analysis.cli import main\n"
    "code = main(sys.argv[1:])\n"
    "time.sleep(1)\n"
    "def up(p):\n"
    "    try: return b') Z' not in open(f'/proc/{p}/stat', 'rb').read()\n"
    "    except OSError: return False\n"
    "alive = [p for p in started if up(p)]\n"
    "if alive: print(f'crawlergrip: error: worker {alive} still runs', file=sys.stderr); sys.exit(1)\n"
    "sys.exit(code)\n"
)

#: Starts ``python -m analysis`` argv[2:] (signal argv[1]) and kills it once two workers run;
#: exit 0 when every worker is gone 5 s later, 1 (naming them) otherwise.
_KILL_PARENT = (
    "import os, signal, subprocess, sys, time\n"
    "from pathlib import Path\n"
    "def kids(pid):\n"
    "    out = []\n"
    "    for d in Path('/proc').iterdir():\n"
    "        try: st = (d / 'stat').read_bytes()\n"
    "        except OSError: continue\n"
    "        if d.name.isdigit() and int(st[st.rfind(b')') + 2 :].split()[1]) == pid:\n"
    "            out.append(int(d.name))\n"
    "    return out\n"
    "def running(pid):\n"
    "    try: st = open(f'/proc/{pid}/stat', 'rb').read()\n"
    "    except OSError: return False\n"
    "    return st[st.rfind(b')') + 2:st.rfind(b')') + 3] not in (b'Z', b'X')\n"
    "p = subprocess.Popen([sys.executable, '-m', 'analysis', *sys.argv[2:]], stdout=subprocess.DEVNULL,\n"
    "                     stderr=subprocess.DEVNULL)\n"
    "t = time.monotonic()\n"
    "while len(kids(p.pid)) < 2 and p.poll() is None and time.monotonic() - t < 50: time.sleep(0.1)\n"
    "time.sleep(1); w = kids(p.pid)\n"
    "os.kill(p.pid, getattr(signal, sys.argv[1])); p.wait()\n"
    "time.sleep(5); left = [x for x in w if running(x)]\n"
    "for x in left: os.kill(x, signal.SIGKILL)\n"
    "if len(w) < 2 or left:\n"
    "    print(f'crawlergrip: error: workers {w}: {left} still ran 5 s after the parent', file=sys.stderr)\n"
    "    sys.exit(1)\n"
    "print(f'workers {w} gone')\n"
)

#: Runs ``python -m analysis`` argv[1:] in its own session and Ctrl-Cs the group after 8 s; exit 0
#: when it stopped within 5 s with status 130 and no traceback.
_CTRL_C = (
    "import os, signal, subprocess, sys, time\n"
    "p = subprocess.Popen([sys.executable, '-m', 'analysis', *sys.argv[1:]], stdout=subprocess.DEVNULL,\n"
    "                     stderr=subprocess.PIPE, text=True, start_new_session=True)\n"
    "time.sleep(8); t = time.monotonic(); os.killpg(p.pid, signal.SIGINT)\n"
    "err = p.communicate(timeout=50)[1]; dt = time.monotonic() - t\n"
    "bad = 'Traceback' in err or p.returncode != 130 or dt > 5\n"
    "if bad: print(err[-1200:].replace(chr(10), ' | '), file=sys.stderr)\n"
    'print(f\'crawlergrip: {"error: " if bad else ""}exit {p.returncode} after {dt:.1f} s, \'\n'
    "      f'{len(err.splitlines())} line(s), traceback: {\"Traceback\" in err}', file=sys.stderr)\n"
    "sys.exit(1 if bad else 0)\n"
)

#: numba installed (find_spec finds it) but failing to import, CRAWLERGRIP_JIT=1: one warning, a trial.
_BROKEN_NUMBA = (
    "import sys, importlib.util\n"
    "sys.modules['numba'] = None\n"
    "f = importlib.util.find_spec\n"
    "importlib.util.find_spec = lambda name, *a: object() if name == 'numba' else f(name, *a)\n"
    "from analysis.cli import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)

#: The Python API cases of item 14: each call must raise a crawlergrip error naming the field.
_API = (
    "import sys\n"
    "from tendon_model.design import GripperDesign, DESIGN_SPACE\n"
    "from planar_sim.objects import ObjectSpec\n"
    "from tendon_model.errors import CrawlergripError\n"
    "mm = dict(l_D=74, l_P=92, l_M=80, r_I=7, R_I=8, R_M=20, k_s=3.1, T_pt=24)\n"
    "calls = {\n"
    "    'from_mm string': (lambda: GripperDesign.from_mm(**{**mm, 'l_D': '74'}), 'l_D'),\n"
    "    'GripperDesign string': (lambda: GripperDesign.paper_optimum(T_max='100'), 'T_max'),\n"
    "    'ObjectSpec bools': (lambda: ObjectSpec('box', True, True), 'width'),\n"
    "    'ObjectSpec friction': (lambda: ObjectSpec('box', 0.05, 0.01, friction='x'), 'friction'),\n"
    "    'sample(-1)': (lambda: DESIGN_SPACE.sample(-1), 'n='),\n"
    "}\n"
    "name = sys.argv[1]; fn, word = calls[name]\n"
    "try:\n"
    "    fn()\n"
    "except CrawlergripError as e:\n"
    "    print(f'crawlergrip: error: {e}', file=sys.stderr); sys.exit(2 if word in str(e) else 1)\n"
    "except Exception as e:\n"
    "    print(f'crawlergrip: error: a bare {type(e).__name__}: {e}', file=sys.stderr); sys.exit(1)\n"
    "print(f'{name}: accepted'); sys.exit(0)\n"
)


def _damaged_cache(d: Path, run) -> None:
    """A model cache (CRAWLERGRIP_CACHE_DIR={d}/cache) whose entry's ``templates`` is a list of names."""
    code = (
        "import json, sys\n"
        "from tendon_model import scalar\n"
        "key = scalar._source_key()\n"
        "p = scalar.cache_dir() / f'scalar-00-{key}.json'\n"
        "p.parent.mkdir(parents=True, exist_ok=True)\n"
        "p.write_text(json.dumps({'key': key, 'variant': [0, 0], 'templates': list(scalar.TEMPLATES)}))\n"
    )
    env = {**_env(_repo[0]), "CRAWLERGRIP_CACHE_DIR": str(d / "cache")}
    subprocess.run([sys.executable, "-c", code], env=env, check=True, cwd=d)


def _design_files(d: Path, run) -> None:
    """d.json and d.toml (Table I), m.csv (three grasp forces), and their bytes in .before."""
    from_mm = "\n".join(f"{k} = {v}" for k, v in TABLE_I_MM.items()) + "\n"
    (d / "d.toml").write_text(from_mm)
    (d / "d.json").write_text(json.dumps(TABLE_I_MM))
    (d / "m.csv").write_text("width [mm],T_m [N],grasp_force [N]\n10,100,21\n20,100,21\n30,100,21\n")


def _unchanged_designs(d: Path) -> str | None:
    if (d / "d.json").read_text() != json.dumps(TABLE_I_MM):
        return "d.json was overwritten"
    if not (d / "d.toml").read_text().startswith("l_D = 74"):
        return "d.toml was overwritten"
    return None


def round2_cases() -> list[Case]:
    """The cases of issue 27 (the second round), in the order of its items."""
    out = []
    g = "concurrent runs (27.1-2)"
    for race in ("mixed objects", "new file"):
        out.append(
            Case(
                g,
                f"two optimize runs on one SQLite file: {race}",
                [str(_repo[0]), "{d}", race],
                "ok",
                python=_RACE,
            )
        )
    g = "workers (27.3-4)"
    out += [
        Case(
            g,
            "score --workers 1000000",
            ["score", "--trials", "1", "--workers", "1000000"],
            words=("--workers=1000000", "per core"),
        ),
        Case(
            g,
            "screen --workers 1000000",
            ["screen", "--samples", "8", "--workers", "1000000"],
            words=("--workers=1000000", "per core"),
        ),
        Case(
            g,
            "optimize --workers 1000000 --oversubscribe",
            [
                "optimize",
                "--study",
                "w",
                "--storage",
                "sqlite:///{d}/w.db",
                "--trials",
                "2",
                "--workers",
                "1000000",
                "--oversubscribe",
            ],
            words=("per core",),
            absent=("w.db",),
        ),
        Case(
            g,
            "score with a refused fork",
            ["score", "--objects", "box:50x10", "--trials", "4", "--workers", "2", "-q"],
            words=("could not start worker process 2 of 2", "--workers"),
            python=_FORK_FAILS,
        ),
        Case(
            g,
            "screen with a refused fork",
            ["screen", "--samples", "60000", "--workers", "2", "--out", "{d}/s.csv", "-q"],
            words=("could not start worker process 2 of 2",),
            python=_FORK_FAILS,
        ),
    ]
    for sig in ("SIGKILL", "SIGTERM"):
        out.append(
            Case(
                g,
                f"{sig} of score: no worker left",
                [sig, "score", "--objects", "box:50x10", "--trials", "300", "--workers", "2", "-q"],
                "ok",
                python=_KILL_PARENT,
            )
        )
        out.append(
            Case(
                g,
                f"{sig} of screen: no worker left",
                [sig, "screen", "--samples", "2000000", "--workers", "2", "-q"],
                "ok",
                python=_KILL_PARENT,
            )
        )
    g = "inputs overwritten (27.5)"
    out += [
        Case(
            g,
            "simulate --design d.json --out d.json",
            ["simulate", "--design", "{d}/d.json", "--out", "{d}/d.json"],
            words=("overwrite the input",),
            setup=_design_files,
            check=_unchanged_designs,
        ),
        Case(
            g,
            "score --design d.toml --out d.toml",
            ["score", "--design", "{d}/d.toml", "--trials", "1", "--out", "{d}/d.toml"],
            words=("overwrite the input",),
            setup=_design_files,
            check=_unchanged_designs,
        ),
        Case(
            g,
            "calibrate --design d.toml --out d.toml",
            ["calibrate", "--design", "{d}/d.toml", "--measurements", "{d}/m.csv", "--out", "{d}/d.toml"],
            words=("overwrite the input",),
            setup=_design_files,
            check=_unchanged_designs,
        ),
    ]
    g = "model cache (27.6)"
    out.append(
        Case(
            g,
            "a cache entry whose templates is a list",
            ["statics", "--design", "paper"],
            "ok",
            env={"CRAWLERGRIP_CACHE_DIR": "{d}/cache"},
            setup=_damaged_cache,
        )
    )
    out.append(
        Case(
            g,
            "simulate on a cache entry whose templates is a list",
            ["simulate", "--object", "cyl:80"],
            "ok",
            env={"CRAWLERGRIP_CACHE_DIR": "{d}/cache"},
            setup=_damaged_cache,
        )
    )
    g = "storages (27.7)"
    for w in ("1", "2"):
        out.append(
            Case(
                g,
                f"sqlite:///:memory: with {w} worker(s)",
                [
                    "optimize",
                    "--study",
                    "m",
                    "--storage",
                    "sqlite:///:memory:",
                    "--trials",
                    "2",
                    "--objective",
                    "analytic",
                    "--no-prune",
                    "--workers",
                    w,
                ],
                words=("in-memory SQLite",),
            )
        )
    g = "sizes (27.8)"
    out += [
        Case(g, "screen --samples 1e12", ["screen", "--samples", "1000000000000"], words=("TB of memory",)),
        Case(
            g,
            "sensitivity sobol --samples 1e9",
            ["sensitivity", "--method", "sobol", "--samples", "1000000000"],
            words=("TB of memory",),
        ),
        Case(
            g,
            "study show --n-boot 1e9",
            ["study", "show", "--study", "o", "--storage", "sqlite:///{d}/o.db", "--n-boot", "1000000000"],
            words=("--n-boot", "10000"),
        ),
    ]
    g = "calibration (27.9)"
    cal = ["calibrate", "--design", "paper", "--measurements", "{d}/m.csv"]
    head = "width [mm],T_m [N],grasp_force [N]\n"
    for name, content, words in [
        ("negative force", head + "10,100,-21\n20,100,21\n", ("row 2", "grasp_force -21 N")),
        ("zero force", head + "10,100,0\n20,100,21\n", ("grasp_force 0 N",)),
        ("a width of 1e300 mm", head + "1e300,100,21\n20,100,21\n", ("width 1e+300 mm",)),
        ("T_m of 1e6 N", head + "10,1e6,21\n20,100,21\n", ("T_m 1e+06 N",)),
        (
            "a duplicated column",
            "width [mm],T_m [N],grasp_force [N],width [mm]\n10,100,21,20\n",
            ("appears twice",),
        ),
        ("degrees under [rad]", "T_m [N],theta_M [rad]\n50,60\n50,70\n", ("unit mix-up",)),
    ]:
        out.append(Case(g, f"calibrate: {name}", cal, words=words, setup=_write("m.csv", content)))
    out.append(
        Case(
            g,
            "calibrate: a CSV with a UTF-8 BOM",
            cal,
            "ok",
            setup=_write("m.csv", b"\xef\xbb\xbf" + (head + "10,100,21\n40,100,21\n80,100,21\n").encode()),
        )
    )
    out.append(
        Case(
            g,
            "calibrate: a fit stuck on its bound is flagged",
            [*cal, "--fit", "F_sl"],
            "ok",
            says=("at the upper bound",),
            setup=_write("m.csv", "T_switch_b [N]\n200\n205\n210\n"),
        )
    )
    g = "Ctrl-C (27.10)"
    out += [
        Case(
            g,
            "Ctrl-C of score",
            ["score", "--objects", "box:50x10,cyl:40", "--trials", "300", "--workers", "2", "-q"],
            "ok",
            python=_CTRL_C,
        ),
        Case(
            g,
            "Ctrl-C of optimize --workers 2",
            [
                "optimize",
                "--study",
                "c",
                "--storage",
                "journal:{d}/c.log",
                "--trials",
                "50",
                "--workers",
                "2",
                "--objective",
                "analytic",
                "--analytic-delay",
                "2",
                "--no-prune",
                "-q",
            ],
            "ok",
            python=_CTRL_C,
        ),
    ]
    g = "CRAWLERGRIP_JIT (27.11)"
    out += [
        Case(
            g,
            f"CRAWLERGRIP_JIT={v}",
            ["design", "show"],
            words=("CRAWLERGRIP_JIT",),
            env={"CRAWLERGRIP_JIT": v},
        )
        for v in ("maybe", "2")
    ]
    out += [
        Case(
            g,
            f"CRAWLERGRIP_JIT={v} is off",
            [],
            "ok",
            says=("False",),
            env={"CRAWLERGRIP_JIT": v},
            python="from planar_sim import jit; print(jit.enabled())",
        )
        for v in ("false", "OFF", "no")
    ]
    out.append(
        Case(
            g,
            "a numba that fails to import",
            ["simulate", "--object", "cyl:80"],
            "ok",
            says=("numba failed to import",),
            env={"CRAWLERGRIP_JIT": "1"},
            python=_BROKEN_NUMBA,
        )
    )
    g = "design files and constants (27.12)"
    dup = json.dumps(TABLE_I_MM)[:-1] + ', "l_D": 60}'
    for name, content, words in [
        ("dup.json", dup, ("'l_D' twice",)),
        ("tmax.toml", _toml({**TABLE_I_MM, "T_max": 1e308}), ("T_max <= 10000 N",)),
        ("k.toml", _toml({**TABLE_I_MM, "K": 1e300}), ("K <= 1e+09 N/m",)),
        ("ke.json", json.dumps({**TABLE_I_MM, "k_e": 1e9}), ("k_e <= 100",)),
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
    out.append(
        Case(
            g,
            "statics of T_max = 1e308",
            ["statics", "--design", "{d}/t.toml"],
            words=("T_max",),
            setup=_write("t.toml", _toml({**TABLE_I_MM, "T_max": 1e308})),
        )
    )
    g = "messages (27.13)"
    out += [
        Case(
            g,
            "calibrate --out x.txt",
            ["calibrate", "--design", "paper", "--measurements", "{d}/m.csv", "--out", "{d}/x.txt"],
            words=("--out", ".toml, .json"),
            setup=_design_files,
        ),
        Case(
            g,
            "sensitivity --target score --trials 0",
            ["sensitivity", "--method", "morris", "--target", "score", "--trials", "0"],
            words=("--trials",),
        ),
        Case(g, "a path with a newline", ["design", "check", "{d}/a\nb.toml"], words=("a\\nb.toml",)),
        Case(
            g,
            "an emoji file name under PYTHONIOENCODING=ascii",
            ["design", "check", "{d}/\U0001f600.toml"],
            "ok",
            env={"PYTHONIOENCODING": "ascii"},
            setup=_write("\U0001f600.toml", _toml(TABLE_I_MM)),
        ),
        Case(
            g,
            "simulate --filmstrip x.PNG",
            ["simulate", "--object", "cyl:80", "--filmstrip", "{d}/x.PNG"],
            "ok",
        ),
        Case(
            g,
            "simulate --out onto a file size limit",
            ["simulate", "--object", "cyl:80", "--out", "{d}/r.json"],
            words=("File too large", "r.json"),
            file_limit=2000,
        ),
    ]
    g = "Python API (27.14)"
    for name in (
        "from_mm string",
        "GripperDesign string",
        "ObjectSpec bools",
        "ObjectSpec friction",
        "sample(-1)",
    ):
        out.append(Case(g, name, [name], python=_API))
    return out


_repo = [REPO]


def _env(repo: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    env["PYTHONPATH"] = str(repo)
    env["PYTHONWARNINGS"] = "ignore::DeprecationWarning"
    return env


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def _runner(repo: Path, cwd: Path, case: Case | None = None) -> Callable[..., subprocess.CompletedProcess]:
    env = _env(repo)
    if case is not None and case.env:
        env.update({k: v.replace("{d}", str(cwd)) for k, v in case.env.items()})
    head = [sys.executable, "-m", "analysis"]
    if case is not None and case.python is not None:
        head = [sys.executable, "-c", case.python]
    fsize = None if case is None else case.file_limit

    def limits() -> None:
        _limit()
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    def run(argv: list[str], timeout: float = TIMEOUT_S, main: bool = False) -> subprocess.CompletedProcess:
        return subprocess.run(
            [*(head if main else [sys.executable, "-m", "analysis"]), *argv],
            cwd=cwd,
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
            preexec_fn=limits if main else _limit,
            stdin=subprocess.DEVNULL,
        )

    return run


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
