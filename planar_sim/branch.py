"""Branched lifts: fork the trial at the lift start, one child process per seed.

:func:`planar_sim.trial.run_trials` shares the closing and the hold of trials that
differ only in their seed (the seed draws only the lift's disturbance): at the lift
start the trial loop (:mod:`planar_sim.trial_loop`) calls :func:`branch_lifts`, which
forks one child per seed but the last; each child simulates its own lift and sends its
result back through a pipe (:func:`child_exit`), and the parent goes on with the last
seed. A fork copies the whole state of the simulation, Chipmunk's cached contact
impulses included, so each result equals the whole trial's bit for bit.
"""

from __future__ import annotations

import os
import pickle
import sys
import warnings
from typing import Any

__all__ = ["Branch", "SimulationError", "branch_lifts", "can_branch", "child_exit"]


class SimulationError(RuntimeError):
    """A trial could not be simulated for a reason of the machine, not of the input (a lost branch)."""


def can_branch() -> bool:
    """Whether :func:`planar_sim.trial.run_trials` can branch the lifts in this process.

    Branching forks the process at the lift start (``os.fork``), so it runs on
    Linux only (macOS forbids forking once its system frameworks are loaded;
    Windows has no fork). Elsewhere :func:`~planar_sim.trial.run_trials` runs each
    trial whole: the same results, only slower.

    Other threads of the process (a progress bar's monitor, a study worker's
    parent watch) do not prevent it: the forked child runs only the simulation
    and writes its result to a pipe, and takes no lock those threads could hold.

    Returns
    -------
    bool
    """
    return sys.platform.startswith("linux") and hasattr(os, "fork")


class Branch:
    """Set in a forked child: the pipe its result goes to."""

    pipe: int | None = None


def child_exit(pipe: int, payload: Any) -> None:
    """End a forked child: send its result (or its exception) to the parent, never return.

    Parameters
    ----------
    pipe : int
        The write end of the child's pipe.
    payload : TrialResult or BaseException
        What the child's lift gave.
    """
    code = 0
    try:
        try:
            data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as e:  # an exception that does not pickle
            data = pickle.dumps(SimulationError(f"lift branch failed: {type(payload).__name__}: {e}"))
            code = 1
        with os.fdopen(pipe, "wb") as f:
            f.write(data)
    except BaseException:
        code = 2
    finally:
        os._exit(code)


def branch_lifts(seeds: list[int], child: Branch) -> tuple[int, list[Any]]:
    """Fork at the lift start: one child per seed but the last, run one after the other.

    Parameters
    ----------
    seeds : list of int
        The trials' seeds, in order.
    child : Branch
        Gets the pipe of a forked child (in the child).

    Returns
    -------
    (int, list of TrialResult)
        The seed this process goes on with and, in the parent, the children's results in
        the order of their seeds (in a child: its own seed and an empty list).

    Raises
    ------
    SimulationError
        A child died without a result.
    """
    done: list[Any] = []
    for s in seeds[:-1]:
        r, w = os.pipe()
        with warnings.catch_warnings():
            # Python >= 3.12 warns of fork in a multi-threaded process in general; the child
            # here touches no lock another thread could hold (see can_branch).
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
        if pid == 0:  # the child: simulate the lift of seed s
            os.close(r)
            child.pipe = w
            return s, []
        os.close(w)
        with os.fdopen(r, "rb") as f:
            data = f.read()
        _, status = os.waitpid(pid, 0)
        if not data:
            raise SimulationError(f"the lift branch of seed {s} died without a result (wait status {status})")
        payload = pickle.loads(data)
        if isinstance(payload, BaseException):
            raise payload
        done.append(payload)
    return seeds[-1], done
