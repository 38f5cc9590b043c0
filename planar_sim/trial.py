"""One whole grasp trial: place, close with the tension ramp, hold, lift under disturbance.

:func:`run_trial` follows the paper's section IV-B as fixed by the project's
protocol (:class:`~planar_sim.protocol.TrialProtocol`):

1. The object rests on the ground centred under the palm; the hand is wide
   open with its lower fingertip ``tip_clearance`` above the ground (or its
   palm just above a tall object).
2. The motor tension ramps linearly from 0 to ``T_max``; the palm rises with
   feedback (and feed-forward of the tip's speed relative to the palm) so that
   the lower fingertip does not go below ``tip_clearance``; it never moves down.
3. Hold at ``T_max`` until the joints settle (at most ``hold_max``), then lift
   the palm at ``lift_speed`` while a force and a torque proportional to the
   lift height push the object's centre, redrawn every ``disturbance_period``.
4. The trial ends when the object moved ``fall_margin`` relative to the palm,
   touched the ground again, or the lift reached ``lift_cap``.

Every step the joint torques are those of :func:`tendon_model.scalar.scalar_model`
(eq. 1 for the tendon, the spring branch of eq. 7-10 and the damping), with
the joint angles and rates read from the bodies; the stops are constraints
(:mod:`planar_sim.hand`); the belt and slider are integrated as in
:mod:`planar_sim.crawler`.

This module is the trial's interface: the checks of the inputs and the set-up.
The loop is :func:`planar_sim.trial_loop.simulate`; its step is defined once, in
:mod:`planar_sim.step` (plain Python, or compiled by numba: :mod:`planar_sim.jit`);
the state checks are :mod:`planar_sim.checks` and the branched lifts
:mod:`planar_sim.branch`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from tendon_model.design import GripperDesign, named_design
from tendon_model.errors import ArgumentError, CrawlergripError
from tendon_model.scalar import step_model

from .branch import Branch, SimulationError, can_branch, child_exit
from .crawler import SliderLaw
from .engine import EngineSettings, engine_settings
from .engines import build_engine
from .objects import ObjectSpec, check_fits
from .protocol import TrialProtocol
from .result import TrialResult
from .trial_loop import package_versions, simulate

__all__ = ["run_trial", "run_trials", "package_versions", "check_seed", "can_branch", "SimulationError"]


def check_seed(seed: Any) -> int:
    """A trial seed as an int, or a :class:`~tendon_model.errors.ArgumentError` naming ``seed``.

    Parameters
    ----------
    seed : int
        An integer >= 0 (a float with no fractional part, e.g. ``3.0``, is
        accepted; bools, NaN, infinities and fractional floats are not).

    Returns
    -------
    int
    """
    bound = "seed >= 0 (an integer)"
    if isinstance(seed, (bool, np.bool_)):
        raise ArgumentError("seed", seed, bound)
    if isinstance(seed, (int, np.integer)):
        value = int(seed)
    elif isinstance(seed, (float, np.floating)) and math.isfinite(seed) and float(seed).is_integer():
        value = int(seed)
    else:
        raise ArgumentError("seed", seed, bound)
    if value < 0:
        raise ArgumentError("seed", seed, bound)
    return value


def _as_design(design: GripperDesign | str) -> GripperDesign:
    return design if isinstance(design, GripperDesign) else named_design(design)


def run_trial(
    design: GripperDesign | str,
    obj: ObjectSpec | str,
    protocol: TrialProtocol | None = None,
    seed: int = 0,
    trace: bool = False,
    engine: str | EngineSettings | None = None,
) -> TrialResult:
    """Simulate one grasp trial.

    Parameters
    ----------
    design : GripperDesign or str
        The hand (SI), or a name/path for :func:`tendon_model.design.named_design`.
    obj : ObjectSpec or str
        The object, or a spec string (``"box:50x10"``, ``"cyl:20"``, ``"poly:..."``, mm).
    protocol : TrialProtocol, optional
        How the trial runs (default: ``TrialProtocol()``).
    seed : int
        Seed of the disturbance (numpy Generator). Same inputs, same result, bit for bit.
    trace : bool
        Record time series (every ``protocol.trace_every`` steps) for plots and animations.
    engine : str or EngineSettings, optional
        The physics beneath the trial: ``"pymunk"`` (default) or ``"mujoco"`` (needs the
        ``mujoco`` extra), or an engine's settings (:mod:`planar_sim.engine`). The trial's
        protocol, torques, disturbance draws and rules are the same in every engine.

    Returns
    -------
    TrialResult

    Raises
    ------
    ArgumentError
        ``seed`` is not an integer >= 0 (see :func:`check_seed`).
    UnknownKeyError
        An unknown engine name.
    CrawlergripError
        The object is wider than the design's open hand (:func:`planar_sim.objects.check_fits`:
        the fingertips would start inside it), or ``design.literal_stopper`` is True: the
        simulator enforces the parallel-link stopper as a physical constraint (a rotary limit joint),
        so the literal reading of eq. 8 (a torque pushing the joint further
        past the stop) cannot be simulated; it exists in :mod:`tendon_model` only.
    """
    return _run(design, obj, protocol, [check_seed(seed)], trace, branch=False, engine=engine)[0]


def run_trials(
    design: GripperDesign | str,
    obj: ObjectSpec | str,
    protocol: TrialProtocol | None = None,
    seeds: Sequence[int] = (0,),
    trace: bool = False,
    branch: bool = True,
    engine: str | EngineSettings | None = None,
) -> list[TrialResult]:
    """Simulate one trial per seed of the same design, object and protocol, sharing the closing.

    The seed draws only the lift's disturbance, so the closing and the hold of
    every trial are the same computation. With ``branch`` they run once: at the
    lift start the process forks one child per seed but the last, each child
    simulates its own lift and sends its result back, and this process goes on
    with the last seed. A fork copies the whole state of the simulation,
    Chipmunk's cached contact impulses included (which a copy of the Pymunk
    space does not carry), so each result equals :func:`run_trial` with that
    seed bit for bit, apart from ``wall_time`` (the closing's time plus the
    trial's own lift). The children run one after the other.

    Parameters
    ----------
    design : GripperDesign or str
        The hand (SI), or a name/path for :func:`tendon_model.design.named_design`.
    obj : ObjectSpec or str
        The object, or a spec string (mm).
    protocol : TrialProtocol, optional
        How the trials run (default: ``TrialProtocol()``).
    seeds : sequence of int
        One trial per seed (integers >= 0), in this order.
    trace : bool
        Record time series (see :func:`run_trial`).
    branch : bool
        Share the closing (default). Without it, or where :func:`can_branch` is
        False, each trial runs whole.
    engine : str or EngineSettings, optional
        The physics engine (see :func:`run_trial`).

    Returns
    -------
    list of TrialResult
        One per seed, in the order of ``seeds``.

    Raises
    ------
    ArgumentError, CrawlergripError
        As :func:`run_trial`; ``seeds`` empty.
    SimulationError
        A branch's child process died without a result.
    """
    seeds = [check_seed(s) for s in seeds]
    if not seeds:
        raise ArgumentError("seeds", seeds, "at least one seed")
    branch = branch and len(seeds) > 1 and can_branch()
    return _run(design, obj, protocol, seeds, trace, branch=branch, engine=engine)


def _run(
    design: GripperDesign | str,
    obj: ObjectSpec | str,
    protocol: TrialProtocol | None,
    seeds: list[int],
    trace: bool,
    branch: bool,
    engine: str | EngineSettings | None = None,
) -> list[TrialResult]:
    """Checks and set-up shared by :func:`run_trial` and :func:`run_trials`."""
    settings = engine_settings(engine)
    design = _as_design(design)
    if design.literal_stopper:
        raise CrawlergripError(
            "literal_stopper=True cannot be simulated: the simulator enforces the parallel-link stopper "
            "as a physical constraint (a rotary limit joint); the literal reading of eq. 8 exists in "
            "tendon_model only (tendon_model.symbolic.Variant)"
        )
    obj = check_fits(design, obj)
    P = protocol if protocol is not None else TrialProtocol()
    if not isinstance(P, TrialProtocol):
        raise TypeError(f"protocol must be a TrialProtocol, got {type(P).__name__}")
    if not branch:
        return [_run_whole(design, obj, P, s, trace, settings) for s in seeds]
    wall0 = time.perf_counter()
    model = step_model(design)
    law = SliderLaw.from_design(design)
    eng = build_engine(settings, design, obj, P)
    child = Branch()
    try:
        out = simulate(design, obj, P, seeds, trace, model, law, eng, settings, wall0, child)
    except BaseException as e:
        if child.pipe is not None:
            child_exit(child.pipe, e)
        raise
    if child.pipe is not None:
        child_exit(child.pipe, out[0])
    return out


def _run_whole(
    design: GripperDesign, obj: ObjectSpec, P: TrialProtocol, seed: int, trace: bool, settings: EngineSettings
) -> TrialResult:
    wall0 = time.perf_counter()
    model = step_model(design)
    law = SliderLaw.from_design(design)
    eng = build_engine(settings, design, obj, P)
    return simulate(design, obj, P, [seed], trace, model, law, eng, settings, wall0, None)[0]
