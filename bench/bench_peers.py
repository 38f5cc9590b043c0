"""Benchmark: one crawlergrip grasp trial against the same trial in PyBullet and MuJoCo, same run.

Run ``python bench/bench_peers.py`` (``--rounds N``, default 6; ``--trials M`` timed trials per
child, default 2) in an environment with the ``bench`` extra (``pip install -e ".[bench]"``);
an engine that is not installed is skipped with a line saying so. Writes
``bench/results/peers.md``.

What runs, interleaved in rounds that alternate the order (A B C D, then D C B A, ...), each in a
fresh child process of this Python so that imports and start-up stay out of the per-trial times:

- crawlergrip ``run_trial`` of the paper design on ``box:50x10`` and on ``box:150x30``, seed 0;
- the peer scene (``bench/peers``) in PyBullet (50 solver iterations, its default) and in MuJoCo
  (``solref`` 0.004 s), seed 0.

Every child imports, builds, runs one warm-up trial and then times ``--trials`` trials (wall
clock and CPU time of the process); it also reports how long its imports took. In the same
rounds, each trial is also timed as a whole process (``python -c`` that imports and runs one
trial, wall clock from start to exit), and so is ``crawlergrip simulate --design paper
--object box:50x10 --seed 0``, the console script of this environment.

"Steps" are loop steps: ``TrialResult.steps`` for crawlergrip (its loop runs at
``TrialProtocol().dt`` with ``TrialProtocol().substeps`` Pymunk steps each, so the table also
gives Pymunk steps) and 6,700 steps of 1 ms for the peers. The machine, its load average at
the start and end, and the versions are written beside the table: absolute times depend on
the machine and its load, only the ratios (taken in the same run) transfer.

Timings are never asserted in tests. The table is written by ``bench/peers_report.py``.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import importlib.util
import json
import os
import platform
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))  # peers_report, also when loaded by path

from peers_report import JIT_PREFIX, MJ_PREFIX, OBJECTS, PEERS, report  # noqa: E402

BENCH = Path(__file__).resolve().parent
ENGINE_MODULE = {"pybullet": "pybullet", "mujoco": "mujoco"}

# One trial as a whole process: imports, build, one trial, exit (wall clock measured by the parent).
_PROC_CODE = {
    "crawlergrip": (
        "from planar_sim.trial import run_trial\n"
        "from tendon_model.design import GripperDesign\n"
        "run_trial(GripperDesign.paper_optimum(), 'box:50x10', seed=0)\n"
    ),
    "pybullet": (
        "import sys\nsys.path.insert(0, {bench!r})\nfrom peers.pybullet_scene import Scene\nScene().run(0)\n"
    ),
    "mujoco": (
        "import sys\nsys.path.insert(0, {bench!r})\nfrom peers.mujoco_scene import Scene\nScene().run(0)\n"
    ),
}


# children


def _child(job: str, trials: int, calm: bool = False) -> None:
    """Import, build, warm up, then time ``trials`` trials of ``job``; print one JSON line.

    ``job`` is ``crawlergrip:<object>``, ``pybullet`` or ``mujoco``. The JSON has ``import``
    (s), ``build`` (s, peers only), ``first`` (the warm-up trial's wall time, s) and ``runs``:
    per trial ``wall`` and ``cpu`` (s), ``steps``, ``dt`` (s) and what happened to the object.
    With ``calm`` a peer child also runs one untimed trial without the disturbance (``calm``),
    to show that its grasp holds the box through the whole lift.
    """
    t0 = time.perf_counter()
    if job.startswith("crawlergrip"):
        from planar_sim import jit
        from planar_sim.protocol import TrialProtocol
        from planar_sim.trial import run_trial
        from tendon_model.design import GripperDesign

        compiled = job.startswith(JIT_PREFIX)
        engine = "mujoco" if job.startswith(MJ_PREFIX) else "pymunk"
        jit.enable(compiled)  # imports numba and compiles the ramp when on (counted as import)
        t_import = time.perf_counter() - t0
        obj = job.split(":", 1)[1]
        design = GripperDesign.paper_optimum()
        substeps = TrialProtocol().substeps

        def one() -> dict:
            w0, c0 = time.perf_counter(), time.process_time()
            r = run_trial(design, obj, seed=0, engine=engine)
            wall, cpu = time.perf_counter() - w0, time.process_time() - c0
            return {
                "wall": wall,
                "cpu": cpu,
                "wall_time": r.wall_time,
                "steps": r.steps,
                "dt": r.dt,
                "substeps": substeps,
                "outcome": r.outcome,
                "lift_height": r.lift_height,
            }

        build = None
    else:
        sys.path.insert(0, str(BENCH))
        if job == "pybullet":
            from peers.pybullet_scene import Scene
        else:
            from peers.mujoco_scene import Scene
        t_import = time.perf_counter() - t0
        tb = time.perf_counter()
        sc = Scene()
        build = time.perf_counter() - tb

        def one() -> dict:
            return sc.run(0)

    w0 = time.perf_counter()
    one()  # warm-up: the first trial of a process (crawlergrip generates its model code here)
    first = time.perf_counter() - w0
    runs = [one() for _ in range(trials)]
    out = {"job": job, "import": t_import, "build": build, "first": first, "runs": runs}
    if build is None and not compiled and engine == "pymunk":
        out["engine"] = _engine_time(lambda: run_trial(design, obj, seed=0))
        out["calls"] = _call_costs(design, obj)
    if calm and build is not None:
        out["calm"] = sc.run(0, f_per_m=0.0)
    print(json.dumps(out))


def _engine_time(trial: Callable[[], Any]) -> dict:
    """Run one more crawlergrip trial with every Chipmunk step timed: how much of it is the engine.

    The Pymunk engine calls ``cpSpaceStep`` through ``planar_sim.world``'s handle on Chipmunk's
    library (taken when the engine is built); for this one trial that handle is swapped for one
    that times each call with ``perf_counter``. The time of an empty interval (two clock
    reads) is measured here and taken off per step. Returns the engine's seconds, the number
    of Pymunk steps and the trial's loop steps (checked to agree with the substeps).
    """
    import planar_sim.world as trial_mod
    from planar_sim import jit
    from planar_sim.protocol import TrialProtocol

    was_compiled = jit.enabled()
    jit.enable(False)  # the Python loop's steps, each through the handle timed here
    real = trial_mod._space_step
    clock = time.perf_counter
    step = real
    acc = [0.0, 0]

    def timed_step(space: Any, h: float) -> None:
        t = clock()
        step(space, h)
        acc[0] += clock() - t
        acc[1] += 1

    trial_mod._space_step = timed_step
    try:
        r = trial()
    finally:
        trial_mod._space_step = real
        jit.enable(was_compiled)
    n_empty, total = 20000, 0.0
    for _ in range(n_empty):
        t = clock()
        total += clock() - t
    empty = total / n_empty
    if acc[1] != r.steps * TrialProtocol().substeps:
        raise RuntimeError(f"timed {acc[1]} Chipmunk steps for {r.steps} loop steps: the trial loop changed")
    return {"step_s": acc[0] - acc[1] * empty, "pymunk_steps": acc[1], "steps": r.steps, "empty_s": empty}


def _call_costs(design: Any, obj: str, n: int = 20000) -> dict[str, float]:
    """Seconds per call of what the trial loop calls every loop step, each timed alone in a loop.

    The batch read of every body's state, the batch write of the forces and torques (once
    per Pymunk step), the tendon model's ``actuation``, ``passive`` and ``x_t`` (twice), and the
    belt's position set: the calls a Python loop over Pymunk cannot skip, whatever its
    arithmetic. ``per_loop_step`` adds them up as the loop makes them.
    """
    import timeit

    from pymunk._chipmunk_cffi import lib as cp

    from planar_sim.objects import parse_object
    from planar_sim.protocol import TrialProtocol
    from planar_sim.world import BodyBatch, build_world
    from tendon_model.scalar import scalar_model

    P = TrialProtocol()
    w = build_world(design, parse_object(obj), P)
    h = w.hand
    b = BodyBatch(w.space, (h.pp1, h.dp1, h.pp2, h.dp2, h.belt, h.palm, w.body))
    c, each, c_belt = w.space._space, b.each, h.belt._body
    m = scalar_model(design)

    def read() -> None:
        b.get_arr.num = 0
        each(c, b.get_fn, b.get_data)

    def write() -> None:
        b.set_arr.num = 0
        each(c, b.set_fn, b.set_data)

    calls = {
        "read": read,
        "write": write,
        "actuation": lambda: m.actuation(0.3, 0.5, 0.3, 0.5, 10.0, 5.0),
        "passive": lambda: m.passive(0.3, 0.5, 0.3, 0.5, 0.1, 0.1, 0.1, 0.1),
        "x_t": lambda: m.x_t(0.3, 0.5, 0.01),
        "belt position": lambda: cp.cpBodySetPosition(c_belt, (1.0, 2.0)),
    }
    empty = min(timeit.repeat(lambda: None, number=n, repeat=3)) / n
    out = {k: min(timeit.repeat(f, number=n, repeat=3)) / n - empty for k, f in calls.items()}
    per_step = {"read": 1, "write": P.substeps, "actuation": 1, "passive": 1, "x_t": 2, "belt position": 1}
    out["per_loop_step"] = sum(out[k] * per_step[k] for k in per_step)
    return out


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = "1"  # every engine here is single-threaded; keep BLAS pools out
    return env


def _run_child(job: str, trials: int, calm: bool) -> dict:
    res = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--child", job, "--trials", str(trials)]
        + (["--calm"] if calm else []),
        env=_child_env(),
        capture_output=True,
        text=True,
        check=True,
    )
    # PyBullet prints its build time on stdout: the JSON is the last line
    return json.loads(res.stdout.strip().splitlines()[-1])


def _time_process(argv: list[str]) -> dict[str, float]:
    """Wall clock (start to exit) and CPU time (user + system) of one whole process, s."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, env=_child_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {"wall": wall, "cpu": (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)}


# the machine


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _load() -> str:
    try:
        return "{:.2f} / {:.2f} / {:.2f}".format(*os.getloadavg())
    except OSError:
        return "unknown"


def _versions(peers: list[str]) -> str:
    from planar_sim.trial import package_versions

    v = dict(package_versions())
    for name in peers:
        v[name] = importlib.metadata.version(name)
    return ", ".join(f"{k} {val}" for k, val in v.items())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=6, help="alternating rounds (default 6)")
    ap.add_argument(
        "--trials", type=int, default=2, help="timed trials per child after a warm-up (default 2)"
    )
    ap.add_argument("--out", default=str(BENCH / "results" / "peers.md"), help="table to write")
    ap.add_argument(
        "--note",
        default="",
        help="a sentence on the machine's state to print beside the load (e.g. what else ran)",
    )
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--calm", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(args.child, args.trials, args.calm)
        return

    load_start = _load()
    peers, skipped = [], []
    for name in PEERS:
        if importlib.util.find_spec(ENGINE_MODULE[name]) is None:
            skipped.append(f"{PEERS[name]}: `{name}` is not installed (it comes with the `bench` extra)")
        else:
            peers.append(name)
    for line in skipped:
        print("skipped:", line, file=sys.stderr)
    jobs = [f"crawlergrip:{o}" for o in OBJECTS]
    from planar_sim import jit

    if jit.available():
        skipped.append(f"crawlergrip with the compiled loop: {jit.available()}")
    else:
        jobs += [f"{JIT_PREFIX}{o}" for o in OBJECTS]
    if "mujoco" in peers:
        jobs += [f"{MJ_PREFIX}{o}" for o in OBJECTS]
    jobs += peers
    script = Path(sys.executable).parent / "crawlergrip"
    procs: dict[str, list[str]] = {
        "crawlergrip": [sys.executable, "-c", _PROC_CODE["crawlergrip"]],
    }
    if script.exists():
        procs["simulate"] = [
            str(script),
            "simulate",
            "--design",
            "paper",
            "--object",
            "box:50x10",
            "--seed",
            "0",
        ]
    else:
        skipped.append(f"`crawlergrip simulate`: no console script beside {Path(sys.executable).name}")
    for name in peers:
        procs[name] = [sys.executable, "-c", _PROC_CODE[name].format(bench=str(BENCH))]

    trial_runs: dict[str, list[dict]] = {j: [] for j in jobs}
    child_info: dict[str, list[dict]] = {j: [] for j in jobs}
    proc_times: dict[str, list[dict[str, float]]] = {p: [] for p in procs}
    order = [("trial", j) for j in jobs] + [("process", p) for p in procs]
    for r in range(args.rounds):
        for kind, key in order if r % 2 == 0 else order[::-1]:
            if kind == "trial":
                out = _run_child(key, args.trials, calm=r == 0)
                trial_runs[key] += out["runs"]
                child_info[key].append(out)
            else:
                proc_times[key].append(_time_process(procs[key]))
        print(f"round {r + 1}/{args.rounds} done (load {_load()})", file=sys.stderr, flush=True)

    meta = {
        "date": datetime.date.today().isoformat(),
        "cpu": _cpu_model(),
        "cores": str(os.cpu_count()),
        "load_start": load_start,
        "load_end": _load(),
        "versions": _versions(peers),
        "note": args.note,
    }
    text = report(trial_runs, child_info, proc_times, skipped, meta, args.rounds, args.trials)
    print(text)
    Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
