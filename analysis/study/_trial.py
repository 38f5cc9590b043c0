"""The function each study worker hands to ``study.optimize``, and a trial's recorded value.

:class:`TrialObjective` guards the shared budget, prunes designs that break a
rule, evaluates the design (the simulated score, in stages with a pruner, or
the statics goals) and records the result as the trial's user attributes;
:func:`trial_value` is the value a trial is ranked by.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from tendon_model.design import DESIGN_SPACE, DesignSpace, GripperDesign
from tendon_model.errors import ArgumentError, DesignError

from .._util import json_safe, versions
from ._simulation import SimulationObjective
from ._space import design_mm, suggest_design
from ._workers import BUDGET_FAIL_ATTR, SurplusTrial, budget_count, fail_lost_local_trials

__all__ = ["TrialObjective", "trial_value"]


def _score_fields(res: Any) -> dict[str, Any]:
    """The user attributes of a scored trial from a ``DesignScore``-like result (JSON-safe)."""
    d = res.to_dict() if hasattr(res, "to_dict") else {}
    objs = []
    for o in d.get("objects", getattr(res, "objects", [])):
        o = o.to_dict() if hasattr(o, "to_dict") else dict(o)
        objs.append(
            {
                "object": o.get("object"),
                "mean_lift_height": o.get("mean_lift_height"),
                "heights": o.get("lift_heights", o.get("heights")),
                "outcomes": o.get("outcomes"),
                "seeds": o.get("seeds"),
                "invalid_reasons": o.get("invalid_reasons"),
            }
        )
    out = {
        "score": getattr(res, "score", d.get("score")),
        "mean": getattr(res, "mean", d.get("mean")),
        "minimum": getattr(res, "minimum", d.get("minimum")),
        "valid": bool(getattr(res, "valid", d.get("valid", True))),
        "objects": objs,
    }
    if "score_valid_trials" in d:
        out["score_valid_trials"] = d["score_valid_trials"]
    if "engines" in d:  # a study over several engines: each engine's score and ratio
        out["engine_scores"] = d["engines"]
    return json_safe(out)


def trial_value(trial: Any, config: Mapping[str, Any] | None) -> float | None:
    """A trial's value for ranking: its value, or in a multi-objective study its ``score`` goal
    (the first goal when ``score`` is not one); None when it has none.

    Parameters
    ----------
    trial : optuna.trial.FrozenTrial
    config : mapping, optional
        The study's :data:`CONFIG_ATTR` (its ``objectives``).
    """
    vals = trial.values
    if not vals:
        return None
    objs = list((config or {}).get("objectives") or ["score"])
    i = objs.index("score") if "score" in objs else 0
    return float(vals[i]) if i < len(vals) else None


@dataclass
class TrialObjective:
    """The function each worker hands to ``study.optimize``: budget guard, pruning, evaluation, record.

    Picklable. ``evaluate`` is ``design -> DesignScore``-like, ``rules`` is
    ``design -> list of failed rule names`` (None: no pruning), ``n_trials``
    the study's budget, ``constants`` the non-optimized fields (SI).
    ``search`` (a :class:`~analysis.study.SearchSpace`) and ``base`` (the base
    design) replace ``space`` and ``constants`` when given; ``objectives`` are
    the goals (:mod:`analysis.study._metrics`; two or more: a tuple of values);
    ``pruner`` a recorded :func:`pruner_config` (the simulated score is then made
    in stages, :func:`analysis.scoring.score_design_staged`, objects in
    ``order``, and reported to Optuna after each object of stage 1).
    """

    evaluate: Callable[[GripperDesign], Any]
    rules: Callable[[GripperDesign], list[str]] | None
    n_trials: int
    constants: dict[str, Any]
    space: DesignSpace = DESIGN_SPACE
    host: str = field(default_factory=socket.gethostname)
    #: ``{"dt": s, "hash": ...}`` of the simulation protocol, recorded on every scored trial.
    protocol_info: dict[str, Any] | None = None
    search: Any = None
    base: GripperDesign | None = None
    objectives: tuple[str, ...] = ("score",)
    pruner: dict[str, Any] | None = None
    order: tuple[int, ...] | None = None

    def __call__(self, trial: Any) -> float:
        import optuna

        trial.set_user_attr("worker", {"host": self.host, "pid": os.getpid()})
        # Trials of local processes that are gone are failed first: they must not hold the budget.
        trials = trial.study.get_trials(deepcopy=False)
        if fail_lost_local_trials(trial.study, trials):
            trials = trial.study.get_trials(deepcopy=False)
        # Budget guard: count the budgeted trials numbered before this one.
        before = [t for t in trials if t.number < trial.number]
        if budget_count(before) >= self.n_trials:
            trial.set_user_attr("surplus", True)
            trial.study.stop()
            raise SurplusTrial(f"trial {trial.number} is over the budget of {self.n_trials}")
        if "origin" not in trial.user_attrs:
            trial.set_user_attr("origin", "sampler")
        t0 = time.perf_counter()
        try:
            return self._evaluate(trial, t0)
        except optuna.TrialPruned:
            raise
        except Exception as e:
            trial.set_user_attr(BUDGET_FAIL_ATTR, f"{type(e).__name__}: {e}"[:2000])
            trial.set_user_attr("traceback", traceback.format_exc()[-4000:])
            trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
            raise

    def _evaluate(self, trial: Any, t0: float) -> float | tuple[float, ...]:
        import optuna

        from ._metrics import needs_simulation, statics_value

        if self.search is not None:
            try:
                design = self.search.suggest(trial, self.base)
            except DesignError as e:
                trial.set_user_attr("pruned_reason", "constraint")
                trial.set_user_attr("constraint", str(e))
                trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
                raise optuna.TrialPruned(f"breaks a design rule: {e}") from None
            trial.set_user_attr("design_mm", self.search.design_mm(design))
        else:
            design = suggest_design(trial, self.space, self.constants)
            trial.set_user_attr("design_mm", design_mm(design))
        if self.rules is not None:
            failed = list(self.rules(design))
            if failed:
                trial.set_user_attr("pruned_reason", "infeasible")
                trial.set_user_attr("failed_rules", [str(r) for r in failed])
                trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
                raise optuna.TrialPruned(f"fails quasi-static rules: {', '.join(map(str, failed))}")
        values: dict[str, float] = {}
        if needs_simulation(self.objectives):
            res = self._staged(trial, design, t0) if self.pruner is not None else self.evaluate(design)
            fields_ = _score_fields(res)
            for k, v in fields_.items():
                trial.set_user_attr(k, v)
            trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
            trial.set_user_attr("versions", versions("optuna", "SQLAlchemy"))
            if self.protocol_info is not None:
                trial.set_user_attr("protocol", dict(self.protocol_info))
            if isinstance(self.evaluate, SimulationObjective):
                from planar_sim import jit

                trial.set_user_attr("jit", jit.enabled())
            if not fields_["valid"] or fields_["score"] is None:
                trial.set_user_attr("pruned_reason", "invalid_simulation")
                raise optuna.TrialPruned("the simulation became unphysical in at least one trial")
            values.update(
                {k: float(fields_[k]) for k in ("score", "mean", "minimum") if k in self.objectives}
            )
        for o in self.objectives:
            if o not in values:
                values[o] = statics_value(o, design)
        if self.objectives != ("score",):
            trial.set_user_attr("objective_values", {o: values[o] for o in self.objectives})
            trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
        if len(self.objectives) == 1:
            return float(values[self.objectives[0]])
        return tuple(float(values[o]) for o in self.objectives)

    def _staged(self, trial: Any, design: GripperDesign, t0: float) -> Any:
        """The simulated score in stages, reported to Optuna after each object of stage 1."""
        import optuna

        from ..scoring import score_design_staged

        ev = self.evaluate
        if not isinstance(ev, SimulationObjective):
            raise ArgumentError("pruner", self.pruner["name"], "needs the simulation objective")

        def on_step(k: int, value: float, done: list[dict[str, Any]]) -> None:
            bad = [r for r in done if r["outcome"] == "invalid"]
            if bad:
                trial.set_user_attr("pruned_reason", "invalid_simulation")
                trial.set_user_attr("pruned_at_step", k)
                trial.set_user_attr("stage1", json_safe(done))
                trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
                raise optuna.TrialPruned(f"the simulation of {bad[0]['object']} became unphysical")
            trial.report(value, k)
            if trial.should_prune():
                trial.set_user_attr("pruned_reason", "pruner")
                trial.set_user_attr("pruner", self.pruner["name"])
                trial.set_user_attr("pruned_at_step", k)
                trial.set_user_attr("pruned_value", value)
                trial.set_user_attr("stage1", json_safe(done))
                trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
                raise optuna.TrialPruned(
                    f"{self.pruner['name']} pruner at step {k} (after {done[-1]['object']}): partial "
                    f"eq. 11 {value:.4g} is below the trials kept at that step"
                )

        multi = len(ev.engines) >= 2
        first = ev.engines[0] if multi else ev.engine
        scale = 1.0 / float(ev.reference_scores[0]) if multi else 1.0

        def step(k: int, value: float, done: list[dict[str, Any]]) -> None:
            # Over several engines the pruner sees the first engine's partial score over its
            # reference (the same engine and scale for every trial, so the steps compare).
            on_step(k, value * scale, done)

        res = score_design_staged(
            design,
            objects=ev.objects,
            trials=ev.trials,
            seed=ev.seed,
            protocol=ev.protocol,
            randomize=ev.randomize,
            trial_fn=ev.trial_fn,
            order=self.order,
            on_step=step,
            engine=first,
        )
        if not multi:
            return res
        return ev.ensemble([res, *(ev.score_in(design, e) for e in ev.engines[1:])])
