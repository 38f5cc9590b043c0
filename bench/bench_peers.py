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

Timings are never asserted in tests.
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
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

BENCH = Path(__file__).resolve().parent
OBJECTS = ("box:50x10", "box:150x30")
PEERS = {"pybullet": "PyBullet, 50 iterations (default)", "mujoco": "MuJoCo, solref 0.004 s"}
ENGINE_MODULE = {"pybullet": "pybullet", "mujoco": "mujoco"}
JIT_PREFIX = "crawlergrip+jit:"  # a crawlergrip run with the opt-in compiled loop (planar_sim.jit)
MJ_PREFIX = "crawlergrip+mujoco:"  # a crawlergrip trial with MuJoCo as its engine (engine="mujoco")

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


# the report


def _med(xs: list[float]) -> float:
    return statistics.median(xs)


def _fmt_range(xs: list[float], scale: float = 1.0, fmt: str = "{:.3f}") -> str:
    return f"{fmt.format(_med(xs) * scale)} ({fmt.format(min(xs) * scale)}-{fmt.format(max(xs) * scale)})"


def report(
    trial_runs: dict[str, list[dict]],
    child_info: dict[str, list[dict]],
    proc_times: dict[str, list[dict[str, float]]],
    skipped: list[str],
    meta: dict[str, str],
    rounds: int,
    trials: int,
) -> str:
    """Markdown of the measured medians and ratios."""
    lines = [
        "# One grasp trial: crawlergrip against the peer scene in PyBullet and MuJoCo (same run)",
        "",
        f"Measured {meta['date']} on {meta['cpu']} ({meta['cores']} cores); load average (1 / 5 / 15 min) "
        f"{meta['load_start']} at the start and {meta['load_end']} at the end. {meta['note']}",
        "",
        f"Versions: {meta['versions']}.",
        "",
        f"{rounds} rounds, the order of the runs alternating between rounds (A B C D, D C B A, ...); "
        f"each run a fresh child process that imports, builds, runs one warm-up trial and times "
        f"{trials} trials (seed 0). Medians over all timed trials, (min-max) beside them. crawlergrip: "
        "paper design, `run_trial` at its default protocol; its loop steps are `TrialResult.steps`, "
        "each of `TrialProtocol().substeps` Pymunk steps. Peers: the scene of `bench/peers` (two "
        "two-phalanx fingers, a 25 g 50 x 10 mm box, 6,700 steps of 1 ms, tendon torques of eq. 1 "
        "in Python every step).",
        "",
        "**Only the ratios transfer** to another machine: the absolute times depend on this machine "
        "and on its load, and all runs below shared it alike.",
        "",
    ]
    for line in skipped:
        lines.append(f"- skipped: {line}")
    if skipped:
        lines.append("")
    lines += [
        "| run | per trial, wall (s) | per trial, CPU (s) | loop steps | loop dt (ms) | per loop step (us) "
        "| Pymunk steps | per Pymunk step (us) | ms per simulated s | object at the end |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    per = {}
    for key, runs in trial_runs.items():
        wall = [r["wall"] for r in runs]
        cpu = [r["cpu"] for r in runs]
        steps = _med([r["steps"] for r in runs])
        dt = runs[0]["dt"]
        w = _med(wall)
        per[key] = {
            "trial": w,
            "cpu": _med(cpu),
            "step": w / steps,
            "cpu_step": _med(cpu) / steps,
            "best": min(wall),
            "best_step": min(wall) / steps,
            "sim_s": w / (steps * dt),
        }
        if key.startswith("crawlergrip"):
            sub = runs[0]["substeps"]
            ends = sorted({f"{r['outcome']}, lift {r['lift_height'] * 1e3:.0f} mm" for r in runs})
            pym, per_pym = f"{steps * sub:.0f}", f"{w / (steps * sub) * 1e6:.1f}"
            per[key]["pymunk_step"] = w / (steps * sub)
            label = f"crawlergrip `run_trial`, paper design, {key.split(':', 1)[1]}"
            if key.startswith(JIT_PREFIX):
                label += ", compiled loop (`CRAWLERGRIP_JIT=1`)"
            if key.startswith(MJ_PREFIX):
                label += ', engine="mujoco" (MuJoCo steps, not Pymunk\'s)'
                pym, per_pym = "-", "-"
                per[key]["pymunk_step"] = float("nan")
        else:
            held = {r["held"] for r in runs}
            drops = sorted({r["drop_lift"] for r in runs if r["drop_lift"] is not None})
            if held == {True}:
                ends = ["held to the end"]
            else:
                ends = ["dropped at lift " + ", ".join(f"{d * 1e3:.0f} mm" for d in drops)]
            pym = per_pym = "-"
            label = PEERS[key]
        lines.append(
            f"| {label} | {_fmt_range(wall)} | {_med(cpu):.3f} | {steps:.0f} | {dt * 1e3:g} "
            f"| {w / steps * 1e6:.1f} | {pym} | {per_pym} | {w / (steps * dt) * 1e3:.0f} "
            f"| {'; '.join(ends)} |"
        )
    lines += [
        "",
        "Ratios of the medians above. Per trial: peer time / crawlergrip time (how many times "
        "faster the crawlergrip trial is). Per step and per simulated second: crawlergrip time / "
        "peer time (what one crawlergrip step, or one second of its simulated trial, costs against the "
        "peer's). The loop steps differ in length (loop dt above), and so do the trials "
        "(crawlergrip's ends at its lift cap or when the object falls, the peer's runs 6.7 s).",
        "",
        "| crawlergrip run | peer | per trial, wall | per trial, CPU | per loop step | per Pymunk step "
        "| per simulated s |",
        "|---|---|---|---|---|---|---|",
    ]
    cg_keys = [k for k in per if k.startswith("crawlergrip")]
    peer_keys = [k for k in per if not k.startswith("crawlergrip")]
    for ck in cg_keys:
        c = per[ck]
        for pk in peer_keys:
            p = per[pk]
            lines.append(
                f"| {_run_name(ck)} | {PEERS[pk]} | {p['trial'] / c['trial']:.2f}x "
                f"| {p['cpu'] / c['cpu']:.2f}x | {c['step'] / p['step']:.2f} "
                f"| {c['pymunk_step'] / p['step']:.2f} | {c['sim_s'] / p['sim_s']:.2f} |"
            )
    floors = _engine_floor(per, child_info, peer_keys)
    lines += floors
    mj_rows = [
        (o, per[MJ_PREFIX + o], per[f"crawlergrip:{o}"])
        for o in OBJECTS
        if MJ_PREFIX + o in per and f"crawlergrip:{o}" in per
    ]
    if mj_rows:
        lines += [
            "",
            "The second engine's cost (issue 23, item 8): the same crawlergrip trial with "
            '`engine="mujoco"` against the default Pymunk trial, same run (goal: at most 1.5x):',
            "",
            "| object | MuJoCo trial (s) | Pymunk trial (s) | ratio, medians | ratio, fastest runs "
            "| ratio, CPU | goal |",
            "|---|---|---|---|---|---|---|",
        ]
        for o, m, pm in mj_rows:
            r = m["trial"] / pm["trial"]
            lines.append(
                f"| {o} | {m['trial']:.3f} | {pm['trial']:.3f} | {r:.2f} | {m['best'] / pm['best']:.2f} "
                f"| {m['cpu'] / pm['cpu']:.2f} | {'meets' if r <= 1.5 else '**misses**'} |"
            )
    lines += [
        "",
        "Whole processes (wall clock from start to exit: interpreter, imports, build, one trial), "
        "medians over the rounds:",
        "",
        "| process | wall (s) | CPU (s) | ratio to the MuJoCo process, wall | ratio, CPU |",
        "|---|---|---|---|---|",
    ]
    proc_labels = {
        "crawlergrip": "`python -c` run_trial, paper design, box:50x10",
        "simulate": "`crawlergrip simulate --design paper --object box:50x10 --seed 0`",
        "pybullet": "`python -c` peer scene, PyBullet",
        "mujoco": "`python -c` peer scene, MuJoCo",
    }
    proc = {k: {x: [d[x] for d in v] for x in ("wall", "cpu")} for k, v in proc_times.items() if v}
    mj_proc = {x: _med(proc["mujoco"][x]) for x in ("wall", "cpu")} if "mujoco" in proc else None
    for key, ts in proc.items():
        w, c = ts["wall"], ts["cpu"]
        ratio = f"{_med(w) / mj_proc['wall']:.2f} | {_med(c) / mj_proc['cpu']:.2f}" if mj_proc else "- | -"
        lines.append(f"| {proc_labels[key]} | {_fmt_range(w, fmt='{:.2f}')} | {_med(c):.2f} | {ratio} |")
    lines += [
        "",
        "Imports inside the timed children (median, s): "
        + ", ".join(f"{k}: {_med([c['import'] for c in v]):.2f}" for k, v in child_info.items())
        + "; building the peer scene (s): "
        + (
            ", ".join(
                f"{k}: {_med([r['build'] for c in v for r in c['runs']]):.3f}"
                for k, v in child_info.items()
                if not k.startswith("crawlergrip")
            )
            or "-"
        )
        + " (crawlergrip builds its world inside `run_trial`, so its per-trial times include it; "
        "the peers' do not); the first trial of a process, untimed above (s): "
        + ", ".join(f"{k}: {_med([c['first'] for c in v]):.2f}" for k, v in child_info.items())
        + ".",
        "",
    ]
    calm = [(k, c["calm"]) for k, v in child_info.items() for c in v if "calm" in c]
    if calm:
        lines += [
            "Sanity check of the peer scenes without the disturbance (one untimed trial each): "
            + "; ".join(
                f"{PEERS[k]}: {'held to the end' if r['held'] else 'dropped'}, box at "
                f"{r['box_z_end'] * 1e3:.0f} mm for a palm lift of {r['lift_end'] * 1e3:.0f} mm"
                for k, r in calm
            )
            + ". The timed trials run with it (40 N per metre of lift, about 100 N on the 25 g box by "
            "the end of the lift); the table says where they dropped the box, if they did. After a drop "
            "the disturbance stops and the steps go on to 6,700.",
            "",
        ]
    # the goals
    # (goal, wall ratio, CPU ratio, ratio of the fastest runs, bound, True when the ratio must
    # reach the bound, ratio of Chipmunk's steps alone or None)
    goals = []
    for key, tag in (("crawlergrip:box:50x10", ""), (JIT_PREFIX + "box:50x10", ", compiled loop")):
        goals += _goals(per, per.get(key), tag)
    if "simulate" in proc and mj_proc:
        s = proc["simulate"]
        goals.append(
            (
                "`crawlergrip simulate` process within 1.5x of the MuJoCo process",
                _med(s["wall"]) / mj_proc["wall"],
                _med(s["cpu"]) / mj_proc["cpu"],
                min(s["wall"]) / min(proc["mujoco"]["wall"]),
                1.5,
                False,
                None,
            )
        )
    if goals:
        lines += [
            "Against the goals of issue 16 (paper design, box:50x10; the goals are stated for wall "
            "time, the CPU-time ratios are given beside them because they suffer less from a shared, "
            "loaded machine; the last two columns are the ratio with the Python loop at no cost, "
            "Chipmunk's steps alone, from the table of the engine's share above, and whether even "
            "that would meet the goal). The fastest-run column is the ratio of the fastest timed "
            "trial (or process) of each side: on a shared machine a slow-down only adds time, so "
            "the minima are the least disturbed estimate, and they move least between runs of "
            "this bench:",
            "",
            "| goal | wall-time ratio | met | CPU-time ratio | met | fastest runs | met "
            "| Chipmunk alone | reachable |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for g, rw, rc, rb, bound, at_least, re in goals:
            ok = [(r >= bound) if at_least else (r <= bound) for r in (rw, rc, rb)]
            if re is None:
                alone = "- | -"
            else:
                reach = (re >= bound) if at_least else (re <= bound)
                alone = f"{re:.2f} | {'yes' if reach else 'no'}"
            lines.append(
                f"| {g} | {rw:.2f} | {'yes' if ok[0] else 'no'} | {rc:.2f} | {'yes' if ok[1] else 'no'} "
                f"| {rb:.2f} | {'yes' if ok[2] else 'no'} | {alone} |"
            )
        lines.append("")
    return "\n".join(lines)


def _run_name(key: str) -> str:
    """The object of a crawlergrip run, and whether its ramp was compiled or its engine MuJoCo."""
    tag = (
        ", compiled loop"
        if key.startswith(JIT_PREFIX)
        else ", engine mujoco"
        if key.startswith(MJ_PREFIX)
        else ""
    )
    return key.split(":", 1)[1] + tag


def _goals(per: dict[str, dict], cg: dict | None, tag: str) -> list[tuple]:
    """The per-trial and per-step goals of issue 16 for one crawlergrip run (box:50x10), if measured.

    Each is (goal, wall ratio, CPU ratio, ratio of the fastest runs, bound, True when the
    ratio must reach the bound, ratio of Chipmunk's steps alone or None).
    """
    if not cg:
        return []
    out = []
    eng = cg.get("engine")
    if "pybullet" in per:
        p = per["pybullet"]
        out.append(
            (
                f"one trial >= 10x faster than the PyBullet scene{tag}",
                p["trial"] / cg["trial"],
                p["cpu"] / cg["cpu"],
                p["best"] / cg["best"],
                10.0,
                True,
                p["trial"] / eng if eng else None,
            )
        )
    if "mujoco" in per:
        p = per["mujoco"]
        out.append(
            (
                f"one trial >= 2.5x faster than the MuJoCo scene{tag}",
                p["trial"] / cg["trial"],
                p["cpu"] / cg["cpu"],
                p["best"] / cg["best"],
                2.5,
                True,
                p["trial"] / eng if eng else None,
            )
        )
        steps = cg["trial"] / cg["step"]
        out.append(
            (
                f"per loop step within 1.5x of the MuJoCo scene{tag}",
                cg["step"] / p["step"],
                cg["cpu_step"] / p["cpu_step"],
                cg["best_step"] / p["best_step"],
                1.5,
                False,
                eng / steps / p["step"] if eng else None,
            )
        )
    return out


def _engine_floor(per: dict[str, dict], child_info: dict[str, list[dict]], peer_keys: list[str]) -> list[str]:
    """The table of how much of a crawlergrip trial is Chipmunk's own step, and what that bounds.

    Fills ``per[key]["engine"]`` (s per trial) for the goals table. The bound is the trial
    with its Python loop free of cost: the engine's time alone, against the peers' trials.
    """
    rows = []
    for key in [k for k in per if k.startswith("crawlergrip")]:
        eng = [c["engine"] for c in child_info.get(key, []) if "engine" in c]
        if not eng:
            continue
        e = _med([x["step_s"] for x in eng])
        steps = _med([x["steps"] for x in eng])
        per[key]["engine"] = e
        c = per[key]
        cells = [
            f"{e * 1e3:.1f}",
            f"{e / c['trial'] * 100:.0f}%",
            f"{e / _med([x['pymunk_steps'] for x in eng]) * 1e6:.1f}",
            f"{(c['trial'] - e) / steps * 1e6:.1f}",
        ]
        for pk in peer_keys:
            cells.append(f"{per[pk]['trial'] / e:.2f}x")
        if "mujoco" in per:
            cells.append(f"{e / steps / per['mujoco']['step']:.2f}")
        rows.append(f"| {key.split(':', 1)[1]} | " + " | ".join(cells) + " |")
    if not rows:
        return []
    head = [
        "object",
        "Chipmunk's steps per trial (ms)",
        "share of the trial",
        "per Pymunk step (us)",
        "the rest per loop step (us)",
    ]
    head += [f"bound: {PEERS[pk]} trial / Chipmunk alone" for pk in peer_keys]
    if "mujoco" in per:
        head.append("bound: per loop step / MuJoCo step")
    calls = [
        c["calls"] for k in per if k.startswith("crawlergrip") for c in child_info.get(k, []) if "calls" in c
    ]
    tail = []
    if calls:
        names = [k for k in calls[0] if k != "per_loop_step"]
        tail = [
            "",
            "Of that Python, the calls the loop makes every loop step and cannot skip, each timed "
            "alone in a loop in the same children (us per call, medians; a write per Pymunk step, "
            "`x_t` twice): "
            + ", ".join(f"{k} {_med([c[k] for c in calls]) * 1e6:.2f}" for k in names)
            + f"; together **{_med([c['per_loop_step'] for c in calls]) * 1e6:.1f} us per loop step**, "
            "before any of the loop's own arithmetic.",
        ]
    return [
        "",
        "How much of a crawlergrip trial is the engine: each crawlergrip child ran one more trial "
        "with every `cpSpaceStep` call timed (perf_counter around the call, less the time of two "
        "clock reads measured in the same child; medians over the children). The rest is Python: "
        "the controller, the tendon model, the batch reads and writes and the checks. The bound "
        "columns are the ratios a trial would reach if all of that Python cost nothing, at the "
        "same protocol (same steps, same solver iterations):",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
        *rows,
        *tail,
    ]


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
