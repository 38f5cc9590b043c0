"""Pool workers of score and screen under real kills and refused forks (issue 27, items 3 and 4).

- ``kill -9`` and ``kill -TERM`` of a ``python -m analysis score`` (or
  ``screen``) parent: every worker process it started is gone, checked by PID,
  within a few seconds (before, two or three still ran 11 s later).
- A fork that the system refuses (as under ``ulimit -u``; here ``os.fork``
  raises EAGAIN on its second call, since root ignores the process limit):
  the command exits 2 with one line naming the worker that could not start,
  and the one that did start is killed (before: the command never exited).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from analysis.study._workers import pid_is_running

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find the workers")


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": str(REPO), "PYTHONWARNINGS": "ignore::DeprecationWarning"}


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


def _wait_for(cond, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.1)
    return False


COMMANDS = {
    "score": ["score", "--objects", "box:50x10", "--trials", "300", "--workers", "2", "-q"],
    "screen": ["screen", "--samples", "2000000", "--workers", "2", "--out", "{d}/s.csv", "-q"],
}


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["kill-9", "kill-TERM"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_pool_workers_die_with_their_parent(tmp_path, command, sig):
    argv = [a.replace("{d}", str(tmp_path)) for a in COMMANDS[command]]
    p = subprocess.Popen(
        [sys.executable, "-m", "analysis", *argv],
        cwd=tmp_path,
        env=_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert _wait_for(lambda: len(_children(p.pid)) >= 2 or p.poll() is not None, 90), "no workers"
        assert p.poll() is None, f"{command} ended before it could be killed: {p.stderr.read()[-300:]}"
        time.sleep(1.0)  # the workers are busy with trials now
        workers = _children(p.pid)
        assert len(workers) >= 2
        os.kill(p.pid, sig)
        p.wait(timeout=30)
        # PR_SET_PDEATHSIG kills them at once; the parent watch within its 0.5 s interval.
        gone = _wait_for(lambda: not any(pid_is_running(w) for w in workers), 5.0)
        left = [w for w in workers if pid_is_running(w)]
        assert gone, f"workers {left} of {command} still run after {sig.name} of their parent"
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=10)
        p.stderr.close()
        for w in _children(p.pid):
            os.kill(w, signal.SIGKILL)


#: Runs the command line with ``os.fork`` refusing every call after the first (EAGAIN, as
#: under a process limit), and writes the pids of the children that did start to fd $PID_FD.
_FORK_FAILS = r"""
import errno, os, sys
real_fork = os.fork
started = []
def fork():
    if started:
        raise BlockingIOError(errno.EAGAIN, "Resource temporarily unavailable")
    pid = real_fork()
    if pid:
        started.append(pid)
        os.write(int(os.environ["PID_FD"]), f"{pid}\n".encode())
    return pid
os.fork = fork
from analysis.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize(
    "argv",
    [
        ["score", "--objects", "box:50x10", "--trials", "4", "--workers", "2", "-q"],
        ["screen", "--samples", "60000", "--workers", "2", "--out", "{d}/s.csv", "-q"],
    ],
    ids=["score", "screen"],
)
def test_a_refused_fork_is_one_line_and_leaves_no_worker(tmp_path, argv):
    argv = [a.replace("{d}", str(tmp_path)) for a in argv]
    r_fd, w_fd = os.pipe()
    try:
        p = subprocess.Popen(
            [sys.executable, "-c", _FORK_FAILS, *argv],
            cwd=tmp_path,
            env={**_env(), "PID_FD": str(w_fd)},
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            pass_fds=(w_fd,),
        )
        os.close(w_fd)
        w_fd = -1
        try:
            out, err = p.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            for pid in [p.pid, *(int(x) for x in os.read(r_fd, 4096).split())]:
                os.kill(pid, signal.SIGKILL)  # the started worker holds the pipes open too
            p.communicate(timeout=10)
            pytest.fail(f"{argv[0]} hangs after a refused fork")
        pids = [int(x) for x in os.read(r_fd, 4096).split()]
    finally:
        os.close(r_fd)
        if w_fd >= 0:
            os.close(w_fd)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert p.returncode == 2, err
    assert len(lines) == 1, err
    assert "could not start worker process 2 of 2" in lines[0]
    assert "Resource temporarily unavailable" in lines[0] and "--workers" in lines[0]
    assert len(pids) == 1  # one worker did start ...
    assert _wait_for(lambda: not pid_is_running(pids[0]), 5.0)  # ... and is gone


def _interrupt_after(argv: list[str], tmp_path: Path, seconds: float) -> tuple[subprocess.Popen, str, float]:
    """Run the command in its own session, Ctrl-C it (SIGINT to the group, as a terminal does) after
    ``seconds``; returns the process, its stderr and how long it took to stop, s."""
    p = subprocess.Popen(
        [sys.executable, "-m", "analysis", *argv],
        cwd=tmp_path,
        env=_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        time.sleep(seconds)
        assert p.poll() is None, f"ended before Ctrl-C: {p.stderr.read()[-300:]}"
        t0 = time.monotonic()
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=120)
        return p, err, time.monotonic() - t0
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.communicate()


@pytest.mark.slow
def test_ctrl_c_of_score_stops_at_once(tmp_path):
    argv = ["score", "--objects", "box:50x10,cyl:40", "--trials", "300", "--workers", "2", "-q"]
    p, err, stop = _interrupt_after(argv, tmp_path, 8.0)
    assert p.returncode == 130
    assert err.strip().splitlines() == ["crawlergrip: interrupted; finished work was kept"]
    # Before, it waited for the trials in flight (13.5 s); killing the pool takes well under 5 s.
    assert stop < 5.0, f"took {stop:.1f} s to stop"


@pytest.mark.slow
def test_ctrl_c_of_optimize_on_two_workers_prints_no_traceback(tmp_path):
    argv = ["optimize", "--study", "c", "--storage", f"journal:{tmp_path}/c.log", "--trials", "50"]
    argv += ["--workers", "2", "--objective", "analytic", "--analytic-delay", "2", "--no-prune", "-q"]
    p, err, _ = _interrupt_after(argv, tmp_path, 8.0)
    assert p.returncode == 130
    assert "Traceback" not in err, err[-1500:]
    lines = err.strip().splitlines()
    assert lines[-1] == "crawlergrip: interrupted; finished work was kept"
    assert all("interrupted (Ctrl-C): failed, not counted in the budget" in ln for ln in lines[:-1]), lines
    assert len(lines) <= 3  # one line per trial in flight, and the command's own
