"""The simulation objective: :func:`analysis.scoring.score_design` with a study's fixed settings.

:class:`SimulationObjective` is the one wrapper around the simulator that a
study's trials (:mod:`analysis.study._trial`) and the re-scoring of its best
designs (:mod:`analysis.study.rescore`) score through; over two or more
engines its value is :class:`analysis.engines.EnsembleScore`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from tendon_model.design import GripperDesign

__all__ = ["SimulationObjective"]


@dataclass(frozen=True)
class SimulationObjective:
    """:func:`analysis.scoring.score_design` with fixed objects, trials, seed, protocol and randomization.

    The study's objective and the re-scoring of its best designs both score
    through it. Picklable (for worker processes).

    Attributes
    ----------
    objects : tuple of str or None
        Object specs; None: the paper's seven.
    trials : int
        Trials per object.
    seed : int
        Base scoring seed.
    protocol : planar_sim.protocol.TrialProtocol, optional
        How a trial runs (default ``TrialProtocol()``).
    randomize : analysis.scoring.Randomization, optional
        Domain randomization of each trial.
    trial_fn : callable, optional
        Replacement for :func:`planar_sim.run_trial` (tests).
    engine : str or planar_sim.engine.EngineSettings, optional
        The physics engine of a one-engine objective (default Pymunk).
    engines : tuple
        Two or more engines (names or settings): the design is scored in each and the value is
        :class:`analysis.engines.EnsembleScore` (the smallest of score / reference score).
    reference_scores : tuple of float
        With ``engines``: the reference design's score in each (the paper design on the study's
        base, at the study's settings and seeds), recorded when the study is created.
    """

    objects: tuple[str, ...] | None
    trials: int
    seed: int
    protocol: Any = None
    randomize: Any = None
    trial_fn: Callable[..., Any] | None = None
    engine: Any = None
    engines: tuple = ()
    reference_scores: tuple = ()

    def score_in(self, design: GripperDesign, engine: Any, executor: Any = None) -> Any:
        """The design's :class:`~analysis.scoring.DesignScore` in one engine."""
        from ..scoring import score_design

        return score_design(
            design,
            objects=self.objects,
            trials=self.trials,
            seed=self.seed,
            protocol=self.protocol,
            executor=executor,
            randomize=self.randomize,
            trial_fn=self.trial_fn,
            engine=engine,
        )

    def __call__(self, design: GripperDesign, executor: Any = None) -> Any:
        """The design's :class:`~analysis.scoring.DesignScore` (or, over several engines, an
        :class:`~analysis.engines.EnsembleScore`); trials on ``executor`` when given."""
        if len(self.engines) >= 2:
            return self.ensemble([self.score_in(design, e, executor) for e in self.engines])
        return self.score_in(design, self.engine, executor)

    def ensemble(self, runs: list[Any]) -> Any:
        """The :class:`~analysis.engines.EnsembleScore` of one design's runs in :attr:`engines`."""
        from ..engines import EnsembleScore

        names = tuple(r.engine for r in runs)
        return EnsembleScore(names, list(runs), tuple(float(x) for x in self.reference_scores))
