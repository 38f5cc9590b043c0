"""Workers under real kills: they die with their parent; a survivor fails a dead neighbour's trial."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest

from analysis.study import open_study
from analysis.study._workers import pid_is_running

optuna.logging.set_verbosity(optuna.logging.WARNING)
S = optuna.trial.TrialState
REPO = Path(__file__).resolve().parents[2]


def _optimize(*args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen(
        [sys.executable, "-m", "analysis", "optimize", "--objective", "analytic", "--no-prune", *args],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_bytes()
            except OSError:
                continue
            if int(stat[stat.rfind(b")") + 2 :].split()[1]) == pid:
                out.append(int(d.name))
    return out


def _trials(name, st):
    try:
        return open_study(name, st).get_trials(deepcopy=False)
    except Exception:  # not created yet
        return []


def _wait_for(cond, timeout=90.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.2)
    return False


def _reap(p: subprocess.Popen) -> None:
    """Kill ``p`` if it still runs, wait for it and close its pipes (no ResourceWarning)."""
    if p.poll() is None:
        p.kill()
    p.wait(timeout=10)
    for pipe in (p.stdout, p.stderr):
        if pipe is not None:
            pipe.close()


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find the workers")
def test_workers_die_with_their_parent(tmp_path):
    st = f"journal:{tmp_path}/p.log"
    args = ["--study", "p", "--storage", st, "--trials", "500", "--analytic-delay", "0.3"]
    p = _optimize(*args, "--workers", "2", "--oversubscribe")  # two workers even on one core
    try:
        assert _wait_for(lambda: sum(t.state == S.COMPLETE for t in _trials("p", st)) >= 2)
        workers = _children(p.pid)
        assert len(workers) >= 2
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=10)
        gone = _wait_for(lambda: not any(pid_is_running(w) for w in workers), timeout=15)
    finally:
        for w in _children(p.pid) if p.poll() is None else []:
            os.kill(w, signal.SIGKILL)
        _reap(p)
    still = [w for w in workers if pid_is_running(w)]
    for w in still:  # do not leave them running on a failed assertion
        os.kill(w, signal.SIGKILL)
    assert gone, f"workers {still} outlived their killed parent"
    n = len(_trials("p", st))
    time.sleep(1.5)
    assert len(_trials("p", st)) == n  # nobody is adding trials any more


@pytest.mark.slow
def test_survivor_fails_the_trial_of_a_killed_neighbour(tmp_path):
    st = f"journal:{tmp_path}/m.log"
    # one process each (the default is all cores), so each command's pid is its trials' worker
    common = ["--study", "m", "--storage", st, "--trials", "16", "--analytic-delay", "0.3", "--workers", "1"]
    a = _optimize(*common, "--seed", "1")
    b = _optimize(*common, "--seed", "2")
    try:

        def both_running():
            t = _trials("m", st)
            pids = {x.user_attrs.get("worker", {}).get("pid") for x in t if x.state == S.RUNNING}
            return b.pid in pids and a.pid in pids and sum(x.state == S.COMPLETE for x in t) >= 3

        assert _wait_for(both_running)
        os.kill(b.pid, signal.SIGKILL)
        b.wait(timeout=10)
        out, err = a.communicate(timeout=120)
    finally:
        for p in (a, b):
            _reap(p)
    assert a.returncode == 0, err
    assert "Traceback" not in err
    trials = _trials("m", st)
    assert sum(t.state == S.COMPLETE for t in trials) == 16  # the budget, not 15 + one held by the dead
    assert not [t for t in trials if t.state == S.RUNNING]
    lost = [t for t in trials if t.user_attrs.get("lost")]
    assert len(lost) == 1 and lost[0].user_attrs["worker"]["pid"] == b.pid
    assert "running worker" in lost[0].user_attrs["lost"]
