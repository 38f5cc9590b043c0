"""Worker rules in one process: a surplus trial is one log line; lost local trials fail at trial start."""

from __future__ import annotations

import os
import socket
import subprocess
import sys

import optuna
import pytest

from analysis.study import AnalyticObjective, optimize
from analysis.study._objective import TrialObjective
from analysis.study._workers import WorkerJob, join_all, pid_is_running, run_worker

optuna.logging.set_verbosity(optuna.logging.WARNING)


def test_surplus_trial_is_one_log_line_not_a_traceback(tmp_path):
    import logging

    st = f"sqlite:///{tmp_path}/s.db"
    optimize("s", st, n_trials=1, objective=AnalyticObjective(), prune_infeasible=False)
    obj = TrialObjective(evaluate=AnalyticObjective(), rules=None, n_trials=1, constants={})
    # A worker that finds the budget taken does nothing (and sets up its logging).
    assert run_worker(WorkerJob("s", st, "random", 0, 0, obj, None, None, None)) == 0
    records: list[logging.LogRecord] = []
    handler = logging.Handler()
    handler.emit = records.append
    logger = logging.getLogger("optuna")
    logger.addHandler(handler)
    try:
        # The race it guards against: a trial that starts after the budget is taken.
        study = optuna.load_study(study_name="s", storage=st)
        study.optimize(obj, n_trials=2, catch=(Exception,))
    finally:
        logger.removeHandler(handler)
    shown = [r for r in records if r.levelno >= logging.WARNING]
    assert len(shown) == 1 and shown[0].exc_info is None
    msg = shown[0].getMessage()
    assert "Trial 1 closed unevaluated" in msg and "surplus" in msg and "\n" not in msg
    t = study.get_trials(deepcopy=False)[1]
    assert t.state == optuna.trial.TrialState.FAIL and t.user_attrs["surplus"] is True


def test_a_running_worker_fails_lost_local_trials(tmp_path):
    st = f"sqlite:///{tmp_path}/l.db"
    gone = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    dead = {"host": socket.gethostname(), "pid": int(gone.stdout)}
    made = []

    def objective(design):
        if not made:  # while this worker runs, a neighbour on this host dies mid-trial
            t = optuna.load_study(study_name="l", storage=st).ask()
            t.set_user_attr("worker", dead)
            made.append(t.number)
        return AnalyticObjective()(design)

    s = optimize("l", st, n_trials=3, objective=objective, prune_infeasible=False)
    trials = optuna.load_study(study_name="l", storage=st).get_trials(deepcopy=False)
    lost = [x.number for x in trials if x.user_attrs.get("lost")]
    assert lost == made  # failed by the running worker, not by a later restart
    assert s.n_complete == 3 and s.n_running == 0


def test_zombie_counts_as_gone():
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    os.waitid(os.P_PID, p.pid, os.WEXITED | os.WNOWAIT)  # wait for the exit, leave it unreaped
    assert not pid_is_running(p.pid)  # exited, not yet reaped
    p.wait()
    assert pid_is_running(os.getpid())


@pytest.mark.parametrize("n", [1, 3])
def test_join_all_reaps_in_finishing_order(n):
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=os._exit, args=(k,)) for k in range(n)]
    for p in procs:
        p.start()
    seen = []
    join_all(procs, on_exit=lambda p: seen.append(p.exitcode))
    assert sorted(seen) == list(range(n))
