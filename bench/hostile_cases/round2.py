"""The hostile cases of issue 27 (the second round): concurrent runs, workers, caches, sizes, Ctrl-C."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from .common import (
    TABLE_I_MM,
    Case,
    _env,
    _repo,
    _toml,
    _write,
)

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
