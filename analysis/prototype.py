"""The prototype's experiments and the thin-object limit, simulated (Ko 2020, section V).

:func:`thin_limit_sweep` simulates a design lifting plates of one material
over a range of thicknesses and finds the thinnest it lifts off the ground,
the simulated counterpart of :func:`tendon_model.statics.thin.thin_plate_limit`.
The trials use :func:`liftoff_protocol`: the default protocol without the
lift's disturbance and with a 50 mm lift cap, since the metric is about
leaving the ground held, not about holding on under a growing push (the
score's question). A plate counts as lifted when it was held for at least
:data:`LIFTED` (half the cap); a plate that rises a few millimetres and then
slips out of the tips does not.

:func:`prototype_table` scores a design on the prototype's experiments
(:data:`planar_sim.objects.PROTOTYPE_EXPERIMENTS`) and puts each simulated
outcome beside the paper's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from tendon_model.design import GripperDesign

__all__ = ["LIFTED", "ThinSweep", "liftoff_protocol", "thin_limit_sweep", "prototype_table"]

#: Lift (m) a plate must be held to in a lift-off trial to count as lifted: half the 50 mm cap.
LIFTED: float = 0.025


def liftoff_protocol(base: Any = None) -> Any:
    """The protocol of a lift-off trial: ``base`` (default ``TrialProtocol()``), no disturbance, 50 mm cap.

    Parameters
    ----------
    base : TrialProtocol, optional

    Returns
    -------
    TrialProtocol
    """
    from planar_sim.protocol import TrialProtocol

    P = base if base is not None else TrialProtocol()
    return P.replace(c_F=0.0, c_tau=0.0, c_a=0.0, c_alpha=0.0, lift_cap=0.05)


@dataclass
class ThinSweep:
    """A simulated sweep over plate thickness (SI).

    Attributes
    ----------
    thicknesses : list of float
        Plate thicknesses, m, ascending.
    lifts : list of float
        Lift height of each trial, m.
    outcomes : list of str
        Outcome of each trial.
    limit : float
        The thinnest thickness lifted (held to :data:`LIFTED`), m; inf if none.
    specs : list of str
        The object specs simulated.
    """

    thicknesses: list[float]
    lifts: list[float]
    outcomes: list[str]
    limit: float
    specs: list[str] = field(default_factory=list)

    def lifted(self) -> list[bool]:
        """Whether each plate was lifted (held to :data:`LIFTED`, a valid trial)."""
        return [h >= LIFTED and o != "invalid" for h, o in zip(self.lifts, self.outcomes, strict=True)]


def thin_limit_sweep(
    design: GripperDesign,
    plate: str = "default",
    thicknesses: Sequence[float] = tuple(k * 1e-3 for k in range(1, 21)),
    length: float = 0.100,
    seed: int = 0,
    protocol: Any = None,
) -> ThinSweep:
    """Simulate lift-off trials of rigid plates ``box:LxT@plate`` over ``thicknesses``.

    Parameters
    ----------
    design : GripperDesign
    plate : str
        Material name (:data:`tendon_model.materials.MATERIALS`).
    thicknesses : sequence of float
        Plate thicknesses, m (default 1-20 mm in 1 mm steps).
    length : float
        Plate length across the hand, m.
    seed : int
        Trial seed (the lift has no disturbance, so it draws nothing that matters).
    protocol : TrialProtocol, optional
        Base protocol for :func:`liftoff_protocol`.

    Returns
    -------
    ThinSweep
    """
    from planar_sim.trial import run_trial

    P = liftoff_protocol(protocol)
    ts = sorted(float(t) for t in thicknesses)
    suffix = "" if plate == "default" else f"@{plate}"
    specs = [f"box:{length * 1e3:.6g}x{t * 1e3:.6g}{suffix}" for t in ts]
    lifts, outcomes = [], []
    for s in specs:
        r = run_trial(design, s, P, seed=seed)
        lifts.append(r.lift_height)
        outcomes.append(r.outcome)
    sweep = ThinSweep(ts, lifts, outcomes, math.inf, specs)
    sweep.limit = next((t for t, ok in zip(ts, sweep.lifted(), strict=True) if ok), math.inf)
    return sweep


def prototype_table(
    design: GripperDesign, trials: int = 4, seed: int = 0, workers: int = 1, protocol: Any = None
) -> list[dict[str, Any]]:
    """The prototype's experiments: each simulated (``trials`` seeds) beside the paper's outcome.

    Parameters
    ----------
    design : GripperDesign
    trials : int
        Trials per experiment (the score's seeds).
    seed : int
        Base seed.
    workers : int
        Processes.
    protocol : TrialProtocol, optional

    Returns
    -------
    list of dict
        Per experiment: ``name``, ``spec``, ``paper_outcome``, ``outcomes`` (list),
        ``mean_lift_height`` (m), ``reproduced`` (every trial's outcome is the paper's).
    """
    from analysis.scoring import score_design
    from planar_sim.objects import PROTOTYPE_EXPERIMENTS

    s = score_design(
        design, [e.spec for e in PROTOTYPE_EXPERIMENTS], trials=trials, seed=seed, workers=workers,
        protocol=protocol,
    )  # fmt: skip
    rows = []
    for e, o in zip(PROTOTYPE_EXPERIMENTS, s.objects, strict=True):
        rows.append(
            {
                "name": e.name,
                "spec": e.spec,
                "paper_outcome": e.paper_outcome,
                "outcomes": list(o.outcomes),
                "mean_lift_height": o.mean_lift_height,
                "reproduced": all(x == e.paper_outcome for x in o.outcomes),
            }
        )
    return rows
