"""Studies under faults, with real processes: parallel workers, kill -9 mid-trial, resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest

from analysis.study import AnalyticObjective, open_study, optimize

optuna.logging.set_verbosity(optuna.logging.WARNING)
S = optuna.trial.TrialState
REPO = Path(__file__).resolve().parents[2]


def _cli(*args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen(
        [sys.executable, "-m", "analysis", "optimize", *args],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _trials(name: str, storage: str):
    return open_study(name, storage).get_trials(deepcopy=False)


def _check_unique(trials) -> None:
    numbers = [t.number for t in trials]
    ids = [t._trial_id for t in trials]
    assert sorted(numbers) == list(range(len(trials)))  # none lost, none duplicated
    assert len(set(ids)) == len(ids)


@pytest.mark.slow
def test_two_local_workers_on_journal_share_the_budget(tmp_path):
    st = f"journal:{tmp_path}/j.log"
    s = optimize(
        "j", st, n_trials=16, workers=2, objective=AnalyticObjective(delay_s=0.05), prune_infeasible=False
    )
    trials = _trials("j", st)
    _check_unique(trials)
    assert s.n_complete == 16
    assert all(t.state == S.COMPLETE or t.user_attrs.get("surplus") for t in trials)
    pids = {t.user_attrs["worker"]["pid"] for t in trials if t.state == S.COMPLETE}
    assert len(pids) == 2  # both processes did work
    params = [tuple(sorted(t.params.items())) for t in trials if t.state == S.COMPLETE]
    assert len(set(params)) == len(params)  # the two workers never sampled the same point


@pytest.mark.slow
def test_two_commands_join_one_study(tmp_path):
    """Like two machines: two independent `crawlergrip optimize` on one storage."""
    st = f"journal:{tmp_path}/m.log"
    args = [
        "--study",
        "m",
        "--storage",
        st,
        "--trials",
        "12",
        "--objective",
        "analytic",
        "--analytic-delay",
        "0.1",
        "--no-prune",
    ]
    procs = [_cli(*args, "--seed", str(k)) for k in range(2)]
    for p in procs:
        out, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    trials = _trials("m", st)
    _check_unique(trials)
    assert sum(t.state == S.COMPLETE for t in trials) == 12
    assert all(t.state == S.COMPLETE or t.user_attrs.get("surplus") for t in trials)


def _kill_mid_trial(name: str, storage: str, extra: list[str]) -> tuple[list, int]:
    p = _cli(
        "--study",
        name,
        "--storage",
        storage,
        "--trials",
        "100",
        "--objective",
        "analytic",
        "--analytic-delay",
        "0.6",
        "--no-prune",
        "--workers",
        "1",  # one process: its pid is the trial's worker (the default is all cores)
        *extra,
    )
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            time.sleep(0.2)
            try:
                trials = _trials(name, storage)
            except Exception:  # study not created yet
                continue
            done = [t for t in trials if t.state == S.COMPLETE]
            running = [t for t in trials if t.state == S.RUNNING and "design_mm" in t.user_attrs]
            if len(done) >= 3 and running:
                break
        else:
            raise AssertionError("the worker never got going")
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=10)
        for pipe in (p.stdout, p.stderr):  # a killed child's pipes are ours to close
            if pipe is not None:
                pipe.close()
    assert p.returncode == -signal.SIGKILL
    trials = _trials(name, storage)
    running = [t for t in trials if t.state == S.RUNNING]
    assert len(running) == 1  # the killed worker's trial is left RUNNING
    return [t for t in trials if t.state == S.COMPLETE], running[0].number


def _resume_and_check(name: str, storage: str, before: list, lost: int, **kw) -> list:
    target = len(before) + 2
    s = optimize(name, storage, n_trials=target, objective=AnalyticObjective(), prune_infeasible=False, **kw)
    trials = {t.number: t for t in _trials(name, storage)}
    _check_unique(list(trials.values()))
    assert trials[lost].state == S.FAIL  # lost, not counted
    for t in before:  # every finished trial kept as it was
        assert trials[t.number].state == S.COMPLETE
        assert trials[t.number].value == t.value and trials[t.number].params == t.params
    assert s.n_complete == target and s.n_running == 0
    return list(trials.values())


@pytest.mark.slow
def test_kill_9_then_resume_journal(tmp_path):
    st = f"journal:{tmp_path}/k.log"
    before, lost = _kill_mid_trial("k", st, [])
    trials = _resume_and_check("k", st, before, lost)
    lost_t = next(t for t in trials if t.number == lost)
    assert "worker gone" in lost_t.user_attrs["lost"]  # failed by the pid check on resume


@pytest.mark.slow
def test_kill_9_then_resume_sqlite_heartbeat(tmp_path):
    st = f"sqlite:///{tmp_path}/h.db"
    before, lost = _kill_mid_trial("h", st, ["--heartbeat", "1"])
    time.sleep(6.5)  # grace period = 4 heartbeats of 1 s, with margin for a loaded machine
    # resume without our pid check: Optuna's heartbeat alone must fail the lost trial
    import analysis.study._workers as workers_mod

    orig = workers_mod.pid_is_running
    workers_mod.pid_is_running = lambda pid: True
    try:
        trials = _resume_and_check("h", st, before, lost, heartbeat_interval=1)
    finally:
        workers_mod.pid_is_running = orig
    lost_t = next(t for t in trials if t.number == lost)
    assert "lost" not in lost_t.user_attrs
