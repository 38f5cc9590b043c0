"""The table of ``bench/bench_peers.py``: per-trial and whole-process times, the goals, the engine floor.

:func:`report` turns the measured runs (wall clock and CPU s per trial,
imports s, loop steps) into the markdown of ``bench/results/peers.md``; the
run names and the peers' labels are here too, so the measuring script and
the table agree on them.
"""

from __future__ import annotations

import statistics

OBJECTS = ("box:50x10", "box:150x30")
PEERS = {"pybullet": "PyBullet, 50 iterations (default)", "mujoco": "MuJoCo, solref 0.004 s"}
JIT_PREFIX = "crawlergrip+jit:"  # a crawlergrip run with the opt-in compiled loop (planar_sim.jit)
MJ_PREFIX = "crawlergrip+mujoco:"  # a crawlergrip trial with MuJoCo as its engine (engine="mujoco")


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
