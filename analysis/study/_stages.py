"""The staged (pruned) objective's settings: the order of stage 1's objects and the pruner.

With a pruner the simulated score is made in stages
(:func:`analysis.scoring.score_design_staged`): stage 1 runs one trial of each
object in :func:`stage_order` and reports the partial eq. 11 score to Optuna
after each; the pruner (:func:`pruner_config`, :func:`make_pruner`) stops the
trials that fall behind.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from tendon_model.errors import ArgumentError, UnknownKeyError

from .._util import check_int

__all__ = [
    "OBJECT_COST_ORDER",
    "OBJECT_INFO_ORDER",
    "STAGE_ORDERS",
    "PRUNERS",
    "stage_order",
    "pruner_config",
    "make_pruner",
]


#: Stage-1 order of the paper's objects for the pruned objective, cheapest first: mean wall
#: time of one trial over 5 feasible designs sampled from Table I (seed 5), on the 2-core
#: machine of bench/results/study.md: cyl:8 0.089 s, cyl:20 0.105, cyl:80 0.131, box:50x10
#: 0.131, box:150x10 0.138, box:150x30 0.149, box:50x30 0.164 (``bench/bench_study.py``
#: measures it again). Objects not listed keep their order, after these.
OBJECT_COST_ORDER: tuple[str, ...] = (
    "cyl:8",
    "cyl:20",
    "cyl:80",
    "box:50x10",
    "box:150x10",
    "box:150x30",
    "box:50x30",
)


#: Stage-1 order by how well one trial of the object predicts the final score: Spearman rho of
#: trial 0's lift height with the eq. 11 score over the 260 complete designs of the plain
#: 300-trial study of bench/results/study.md: box:50x30 0.77, box:150x10 0.75, box:150x30
#: 0.68, box:50x10 0.56, cyl:80 0.17, cyl:20 0.10, cyl:8 -0.17 (the best designs drop the thin
#: cylinder). After the two cheapest objects (cyl:8, cyl:20) the partial score predicts the
#: final one with rho 0.10; after box:50x30 and box:150x10, 0.6-0.7.
OBJECT_INFO_ORDER: tuple[str, ...] = (
    "box:50x30",
    "box:150x10",
    "box:150x30",
    "box:50x10",
    "cyl:80",
    "cyl:20",
    "cyl:8",
)


#: Stage-1 orders by name.
STAGE_ORDERS: tuple[str, ...] = ("cost", "informative")


#: Pruners of the staged objective by name.
PRUNERS: tuple[str, ...] = ("none", "sha", "hyperband")


def stage_order(objects: Sequence[str] | None, order: str = "cost") -> list[int]:
    """Indices of the study's objects in the order stage 1 runs them.

    ``order="cost"``: cheapest first (:data:`OBJECT_COST_ORDER`); ``"informative"``: the objects
    whose single trial best predicts the final score first (:data:`OBJECT_INFO_ORDER`). Objects
    not listed follow, in their order.
    """
    from planar_sim.objects import PAPER_OBJECTS

    if order not in STAGE_ORDERS:
        raise UnknownKeyError("stage order", order, STAGE_ORDERS)
    names = list(objects) if objects is not None else list(PAPER_OBJECTS)
    table = OBJECT_COST_ORDER if order == "cost" else OBJECT_INFO_ORDER
    rank = {n: k for k, n in enumerate(table)}
    return sorted(range(len(names)), key=lambda i: (rank.get(names[i], len(rank)), i))


def pruner_config(pruner: Any, n_steps: int) -> dict[str, Any] | None:
    """The recorded pruner of a staged study (None: no pruner), from a name or a dict.

    ``"sha"``: Optuna's ``SuccessiveHalvingPruner(min_resource=2, reduction_factor=3)``;
    ``"hyperband"``: ``HyperbandPruner(min_resource=1, max_resource=n_steps, reduction_factor=3)``;
    a dict ``{"name": ..., "min_resource": ..., "reduction_factor": ..., "order": ...}`` or the
    text ``"sha:3:2"`` / ``"sha:2:3:informative"`` (name, min_resource, reduction_factor, stage-1
    order, :func:`stage_order`) sets them. A
    resource is one object's first trial (stage 1 has ``n_steps`` = the number of objects).
    """
    if pruner is None or pruner == "none" or pruner is False:
        return None
    if isinstance(pruner, str) and ":" in pruner:  # "sha:MIN_RESOURCE:REDUCTION_FACTOR[:ORDER]"
        parts = pruner.split(":")
        order = parts.pop() if parts[-1] in STAGE_ORDERS else None
        try:
            nums = [int(x) for x in parts[1:]]
        except ValueError:
            raise ArgumentError(
                "pruner", pruner, "NAME:MIN_RESOURCE[:REDUCTION_FACTOR][:ORDER] with integers"
            ) from None
        pruner = dict(zip(("name", "min_resource", "reduction_factor"), [parts[0], *nums], strict=False))
        if order is not None:
            pruner["order"] = order
    if isinstance(pruner, str):
        pruner = {"name": pruner}
    if not isinstance(pruner, Mapping) or pruner.get("name") not in PRUNERS[1:]:
        name = pruner.get("name") if isinstance(pruner, Mapping) else pruner
        raise UnknownKeyError("pruner", name, PRUNERS)
    keys = ("name", "min_resource", "reduction_factor", "order", "n_steps")
    extra = [k for k in pruner if k not in keys]
    if extra:
        raise UnknownKeyError("pruner setting", extra[0], keys[:4])
    name = pruner["name"]
    mr = check_int("pruner min_resource", pruner.get("min_resource", 2 if name == "sha" else 1), 1, n_steps)
    rf = check_int("pruner reduction_factor", pruner.get("reduction_factor", 3), 2)
    out = {"name": name, "min_resource": mr, "reduction_factor": rf, "n_steps": int(n_steps)}
    order = pruner.get("order", "cost")
    if order not in STAGE_ORDERS:
        raise UnknownKeyError("stage order", order, STAGE_ORDERS)
    if order != "cost":  # recorded only when not the default, so older records stay equal
        out["order"] = order
    return out


def make_pruner(config: Mapping[str, Any] | None) -> Any:
    """The Optuna pruner of a recorded :func:`pruner_config` (``NopPruner`` for None)."""
    import optuna

    if config is None:
        return optuna.pruners.NopPruner()
    if config["name"] == "sha":
        return optuna.pruners.SuccessiveHalvingPruner(
            min_resource=config["min_resource"], reduction_factor=config["reduction_factor"]
        )
    return optuna.pruners.HyperbandPruner(
        min_resource=config["min_resource"],
        max_resource=config["n_steps"],
        reduction_factor=config["reduction_factor"],
    )
