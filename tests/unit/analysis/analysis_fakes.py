"""Tiny stand-ins for the expensive evaluators, importable by worker processes."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np


@dataclass
class FakeTrial:
    lift_height: float
    outcome: str
    invalid_reason: str | None = None


def toy_trial(design, obj, protocol=None, seed=0):
    """A trial whose height is a smooth function of the design plus seeded noise, m."""
    rng = np.random.default_rng(seed)
    name = getattr(obj, "name", obj)
    if name == "cyl:8" and design.T_pt > 40.0:
        return FakeTrial(float("nan"), "invalid", "toy: runaway energy")
    scale = getattr(protocol, "friction_belt", 1.0) if protocol is not None else 1.0
    h = scale * (design.l_D * 5.0 + 0.1 * rng.random())
    return FakeTrial(h, "power" if h > 0.3 else "pinch")


def quadratic(x):
    """Two outputs of a row: sum of squares and the first entry."""
    x = np.asarray(x, dtype=float)
    return np.array([float(np.sum(x**2)), float(x[0])])


class CountingFn:
    """Appends one line per call to a log file (counts calls across processes)."""

    def __init__(self, log: str, fail_on: float | None = None, sleep: float = 0.0):
        self.log = log
        self.fail_on = fail_on
        self.sleep = sleep
        self.config = {"kind": "counting"}

    def __call__(self, x):
        with open(self.log, "a") as f:
            f.write(f"{os.getpid()}\n")
        if self.sleep:
            time.sleep(self.sleep)
        if self.fail_on is not None and x[0] == self.fail_on:
            raise RuntimeError("boom")
        return quadratic(x)


def toy_metrics(batch):
    """Stand-in statics metrics with simple closed forms (SI), vectorized over a DesignBatch."""
    b = batch
    f_min = b.T_max * b.R_M / b.l_P * 1.0
    f_max = 1.5 * f_min
    aperture = b.l_M + 2 * b.l_P * np.cos(np.pi / 6) - 2 * b.link_thickness
    t_b = b.T_pt.copy()
    t_c = b.T_pt + b.k_s * b.x_max
    ejection = np.clip(1.0 - 2.0 * (b.R_I - b.r_I) / b.R_I, 0.0, 1.0)
    band = np.maximum(0.0, np.minimum(t_c, b.T_max) - t_b - 5.0)
    return {
        "grasp_force_min": f_min,
        "grasp_force_max": f_max,
        "grasp_force_flatness": f_min / f_max,
        "aperture_rest": aperture,
        "T_switch_b": t_b,
        "T_switch_c": t_c,
        "switch_margin": b.T_max - t_c,
        "ejection_free_fraction": ejection,
        "draw_in_band_width": band,
    }


def density_trial(design, obj, protocol=None, seed=0):
    """A trial whose height is the object's density / 1000 (m): shows what the trial received."""
    return FakeTrial(getattr(obj, "density", 500.0) / 1000.0, "power")


def dt_trial(design, obj, protocol=None, seed=0):
    """A trial whose height depends on the time step: long DPs lift at dt >= 1 ms, short ones below.

    At the default time step the height is ``5 l_D`` (m); at a smaller dt (the
    reference settings) it is ``10 (0.08 m - l_D)``, so the ranking of designs
    by l_D reverses. Boxes end ``pinch``, other objects ``power``.
    """
    from planar_sim.protocol import TrialProtocol

    default_dt = TrialProtocol().dt
    dt = protocol.dt if protocol is not None else default_dt
    h = 5.0 * design.l_D if dt >= default_dt else 10.0 * (0.08 - design.l_D)
    name = getattr(obj, "name", obj)
    return FakeTrial(h, "pinch" if str(name).startswith("box") else "power")


def dt_objective(design):
    """A study objective: the score of ``dt_trial`` at the default protocol, 1 trial on two objects."""
    from analysis.scoring import score_design

    return score_design(design, ["box:50x10", "cyl:20"], trials=1, seed=0, trial_fn=dt_trial, protocol=None)


def engine_trial(design, obj, protocol=None, seed=0, engine=None):
    """A trial whose height depends on the engine: MuJoCo's is the Pymunk one times 0.5 + l_P (m).

    So the two engines rank designs differently (a longer PP helps only in 'MuJoCo'), and a
    design that is good in one engine alone is caught by the ensemble value.
    """
    from planar_sim.engine import engine_settings

    name = engine_settings(engine).name
    h = 0.2 + design.l_D * 2.0 + 0.01 * (seed % 3)
    if name == "mujoco":
        h = h * (0.5 + design.l_P)
    return FakeTrial(h, "pinch")
