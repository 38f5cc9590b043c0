"""Re-scoring a study's best designs at reference settings.

A study ranks designs by a score made at its own solver settings (the
recorded ``TrialProtocol``, usually ``dt = 1 ms`` and 20 iterations) and with
few trials per object (the paper's 4). Both favour designs whose score
belongs partly to the solver or to the seeds: the optimizer is good at
finding those. :func:`rescore_study` therefore takes the study's best
complete trials (:data:`RESCORE_TOP`, by value) and scores each design again

- at ``protocol.reference()`` of the study's recorded protocol (a quarter of
  the time step and five times the solver iterations, about 8x the cost of a
  trial; :meth:`planar_sim.protocol.TrialProtocol.reference`),
- with :data:`RESCORE_TRIALS` trials per object on the study's objects,
- under the study's domain randomization if it was run with the robust
  objective,
- with a scoring seed other than the study's (``eval_seed + 1`` by default),
  so that the re-score is not biased by the selection on the study's own
  trial seeds,

in parallel over a process pool. The results are cached in the study itself
(a study user attribute keyed by a digest of the reference protocol, the
objects, trials, seed, randomization and trial function), so a second
``crawlergrip study show`` only scores designs that are new in the top list.

Two designs are reported from the re-scored ones:

- **best**: the highest reference score (eq. 11 over the reference trials;
  a design with any invalid reference trial has no score and is not chosen);
- **robust best**: the highest *robust statistic*. For a study run without
  randomization that is the reference ``minimum``, the worst object's mean
  lift height at reference settings (m), ties broken by the reference score:
  a design that holds every object beats one that lifts some objects very
  high and drops another. For a study run with the robust objective the
  reference trials are randomized already, so the statistic is the reference
  score itself (then the two designs coincide).

Units: scores are dimensionless (eq. 11), lift heights m, designs in the mm
convention (lengths mm, ``k_s`` N/mm, ``T_pt`` N).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable, Mapping
from typing import Any

from tendon_model.design import GripperDesign
from tendon_model.errors import CrawlergripError

from .._util import check_int, json_safe
from ._objective import CONFIG_ATTR
from ._rescored import RescoredDesign, RescoreResult, RescoreSettings, _finite, merge_rescore
from ._simulation import SimulationObjective
from ._trial import trial_value

__all__ = [
    "RESCORE_TOP",
    "RESCORE_TRIALS",
    "RESCORE_WORKERS",
    "RescoreSettings",
    "RescoredDesign",
    "RescoreResult",
    "rescore_settings",
    "rescore_study",
    "merge_rescore",
]

#: How many of a study's best complete trials are re-scored.
RESCORE_TOP: int = 10
#: Trials per object at reference settings.
RESCORE_TRIALS: int = 16
#: Worker processes of the re-scoring pool (``crawlergrip study show --workers``).
RESCORE_WORKERS: int = 2

#: Prefix of the study user attribute that caches one set of re-scoring settings.
_CACHE_PREFIX = "crawlergrip_rescore:"


def _config(study: Any) -> dict[str, Any]:
    return dict(study.user_attrs.get(CONFIG_ATTR) or {})


def rescore_settings(
    config: Mapping[str, Any],
    trials: int | None = None,
    seed: int | None = None,
    trial_fn: Callable[..., Any] | None = None,
    engines: Any = None,
) -> tuple[RescoreSettings | None, str | None]:
    """The re-scoring settings of a study from its recorded configuration.

    Parameters
    ----------
    config : mapping
        The study's ``crawlergrip_config`` user attribute.
    trials : int, optional
        Trials per object; default :data:`RESCORE_TRIALS`.
    seed : int, optional
        Base scoring seed; default the study's ``eval_seed + 1``.
    trial_fn : callable, optional
        Replacement for :func:`planar_sim.run_trial` (its name enters the cache digest).
    engines : sequence of str, optional
        Re-score in these engines (two or more; see :class:`RescoreSettings`); default the
        study's own engines when it was run over two or more, else Pymunk alone.

    Returns
    -------
    (RescoreSettings or None, str or None)
        The settings, or None with the reason when the study cannot be
        re-scored (no simulator protocol, e.g. the analytic objective, or a
        recorded protocol this simulator cannot rebuild).
    """
    from planar_sim.protocol import TrialProtocol

    trials = check_int("trials", RESCORE_TRIALS if trials is None else trials, 1, what="trials per object")
    note = None
    if "protocol" not in config:
        base = TrialProtocol()
        note = (
            "the study recorded no protocol (created before protocols were recorded); TrialProtocol() assumed"
        )
    elif config["protocol"] is None:
        return None, "the study has no simulation protocol (analytic objective): nothing to re-score"
    else:
        try:
            base = TrialProtocol.from_dict(dict(config["protocol"]))
        except CrawlergripError as e:
            return None, f"the study's recorded protocol cannot be rebuilt by this simulator ({e})"
    eval_seed = int(config.get("eval_seed") or 0)
    seed = check_int("seed", eval_seed + 1 if seed is None else seed, 0)
    objects = config.get("objects")
    names = _engine_names(
        engines if engines is not None else [e.get("engine") for e in config.get("engines") or ()]
    )
    return (
        RescoreSettings(
            protocol=base.reference().to_dict(),
            objects=None if objects is None else [str(o) for o in objects],
            trials=int(trials),
            seed=int(seed),
            randomization=config.get("randomization") or None,
            constants_mm=dict(config.get("constants_mm") or {}),
            trial_fn=None if trial_fn is None else _qualname(trial_fn),
            note=note,
            engines=names,
        ),
        note,
    )


def _engine_names(engines: Any) -> list[str] | None:
    """Two or more engine names, checked; None for fewer (Pymunk alone)."""
    from planar_sim.engine import engine_list

    names = [e.name for e in engine_list(engines)]
    return names if len(names) >= 2 else None


def engine_reference(protocol: Any, engine: str) -> tuple[Any, Any]:
    """The reference settings of one engine for a study protocol: ``(protocol, engine settings)``.

    Pymunk's reference is the protocol's (:meth:`TrialProtocol.reference`: a quarter of the
    step, five times the iterations); MuJoCo's is its own (:meth:`MujocoSettings.reference`)
    under the study's protocol, whose time step is the trial loop's.
    """
    from planar_sim.engine import engine_settings

    if engine == "pymunk":
        return protocol.reference(), engine_settings("pymunk")
    return protocol, engine_settings(engine).reference()


def _qualname(fn: Callable[..., Any]) -> str:
    name = getattr(fn, "__qualname__", None) or type(fn).__qualname__
    return f"{getattr(fn, '__module__', '?')}.{name}"


def _top_trials(study: Any, top: int) -> list[Any]:
    from optuna.trial import TrialState

    config = _config(study)
    done = [
        t
        for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        if _finite(trial_value(t, config)) is not None and t.user_attrs.get("design_mm")
    ]
    return sorted(done, key=lambda t: (-float(trial_value(t, config)), t.number))[:top]


def _reference_dict(score: Any) -> dict[str, Any]:
    d = score.to_dict()
    return json_safe(
        {
            "score": d["score"],
            "mean": d["mean"],
            "minimum": d["minimum"],
            "valid": d["valid"],
            "n_invalid": d["n_invalid"],
            "objects": [
                {
                    "object": o["object"],
                    "mean_lift_height": o["mean_lift_height"],
                    "lift_heights": o["lift_heights"],
                    "outcomes": o["outcomes"],
                }
                for o in d["objects"]
            ],
            "wall_time_s": d["wall_time_s"],
        }
    )


def rescore_study(
    study: Any,
    *,
    top: int | None = None,
    trials: int | None = None,
    seed: int | None = None,
    workers: int | None = None,
    executor: Any = None,
    progress: bool | None = None,
    use_cache: bool = True,
    trial_fn: Callable[..., Any] | None = None,
    engines: Any = None,
) -> RescoreResult:
    """Re-score a study's best complete trials at reference settings (see the module notes).

    Parameters
    ----------
    study : optuna.Study
        The study (its storage must be writable for the cache).
    top : int, optional
        How many of the best complete trials (by value); default :data:`RESCORE_TOP`.
    trials : int, optional
        Trials per object; default :data:`RESCORE_TRIALS`.
    seed : int, optional
        Base scoring seed; default the study's ``eval_seed + 1``.
    workers : int, optional
        Processes of the pool; default :data:`RESCORE_WORKERS`; 1 scores in this process.
    executor : concurrent.futures.Executor, optional
        Run the trials here instead of a pool of ``workers`` processes.
    progress : bool, optional
        A tqdm bar over the designs on stderr; default: only when stderr is a terminal.
    use_cache : bool
        Read and write the cache in the study's user attributes.
    trial_fn : callable, optional
        Replacement for :func:`planar_sim.run_trial` (tests); picklable for a pool.
    engines : sequence of str, optional
        Re-score in two or more engines (default the study's own; see :func:`rescore_settings`):
        the paper design is re-scored too, and a design's reference value is the smallest over
        the engines of its score over the paper design's score in that engine.

    Returns
    -------
    RescoreResult
    """
    from ..batch import make_pool
    from ..progress import progress_bar
    from ..scoring import Randomization

    top = check_int("top", RESCORE_TOP if top is None else top, 1, what="designs to re-score")
    workers = check_int("workers", RESCORE_WORKERS if workers is None else workers, 1)
    config = _config(study)
    settings, note = rescore_settings(config, trials, seed, trial_fn, engines)
    if settings is None:
        return RescoreResult(study.study_name, None, [], note=note)
    chosen = _top_trials(study, top)
    if not chosen:
        return RescoreResult(study.study_name, settings, [], note="no complete trial to re-score")
    attr = _CACHE_PREFIX + settings.digest()
    cache = dict((study.user_attrs.get(attr) or {}).get("designs", {})) if use_cache else {}
    todo = [t for t in chosen if str(t.number) not in cache]
    multi = settings.engines is not None
    if multi and "paper" not in cache:
        todo = ["paper", *todo]
    score = None
    if todo:
        from planar_sim.protocol import TrialProtocol

        study_protocol = TrialProtocol.from_dict(settings.protocol)
        score = SimulationObjective(
            None if settings.objects is None else tuple(settings.objects),
            settings.trials,
            settings.seed,
            study_protocol,
            Randomization.from_dict(settings.randomization) if settings.randomization else None,
            trial_fn,
        )
        if multi:
            # settings.protocol is the Pymunk reference; each engine gets its own reference.
            study_protocol = (
                TrialProtocol.from_dict(config["protocol"]) if config.get("protocol") else TrialProtocol()
            )
            per_engine = {e: engine_reference(study_protocol, e) for e in settings.engines}
    show = sys.stderr.isatty() if progress is None else bool(progress)
    t0 = time.perf_counter()
    pool = None
    if todo and executor is None and workers > 1:
        pool = make_pool(workers)
    bar = progress_bar(len(todo), "re-scoring at reference settings", show and bool(todo), initial=0)
    finished = False
    try:
        # A study's base design and fixed fields (recorded since issue 25) under its searched values.
        base = {
            **(config.get("base_design_mm") or {}),
            **((config.get("search_space") or {}).get("fixed") or {}),
        }
        for t in todo:
            ex = executor if executor is not None else pool
            if t == "paper":
                design = _paper_design(base, settings.constants_mm)
                design_mm = design.to_mm()
            else:
                design_mm = dict(t.user_attrs["design_mm"])
                design = GripperDesign.from_mm(**{**base, **settings.constants_mm, **design_mm})
            if multi:
                runs = {
                    e: _reference_dict(
                        dataclasses.replace(score, protocol=pe[0], engine=pe[1]).score_in(design, pe[1], ex)
                    )
                    for e, pe in per_engine.items()
                }
                entry = {"design_mm": design_mm, "engines": runs}
            else:
                entry = {"design_mm": design_mm, "reference": _reference_dict(score(design, executor=ex))}
            cache["paper" if t == "paper" else str(t.number)] = entry
            if use_cache:
                _write_cache(study, attr, settings, cache)
            bar.update(1)
        finished = True
    finally:
        bar.close()
        if pool is not None:  # an interrupted run does not wait for the trials still running
            pool.shutdown(wait=finished, cancel_futures=True)
    done_now = {"paper" if t == "paper" else str(t.number) for t in todo}
    if multi:
        for t in chosen:
            c = cache[str(t.number)]
            c["reference"] = _ensemble_reference(c["engines"], cache["paper"]["engines"], settings.engines)
    designs = [
        RescoredDesign(
            rank=k + 1,
            number=t.number,
            value=float(trial_value(t, config)),
            design_mm=dict(t.user_attrs["design_mm"]),
            reference=cache[str(t.number)]["reference"],
            cached=str(t.number) not in done_now,
        )
        for k, t in enumerate(chosen)
    ]
    return RescoreResult(
        study.study_name, settings, designs, note=note, wall_time_s=time.perf_counter() - t0 if todo else 0.0
    )


def _paper_design(base_mm: Mapping[str, Any], constants_mm: Mapping[str, Any]) -> GripperDesign:
    """Table I's optimum on the study's base design and constants (the paper design the ratios use)."""
    from tendon_model.design import OPTIMIZED

    paper = GripperDesign.paper_optimum().to_mm()
    return GripperDesign.from_mm(**{**base_mm, **constants_mm, **{k: paper[k] for k in OPTIMIZED}})


def _ensemble_reference(
    runs: Mapping[str, Any], paper: Mapping[str, Any], engines: list[str]
) -> dict[str, Any]:
    """A design's reference entry over several engines: the smallest ratio to the paper's score.

    ``score`` is that smallest ratio (None when any engine's score is undefined), ``mean`` and
    ``minimum`` the smallest of the engines' (m), ``objects`` the worse engine's per object, and
    ``engines`` each engine's reference score, the paper's and their ratio.
    """
    ratios = {}
    for e in engines:
        a, p = _finite(runs[e].get("score")), _finite(paper[e].get("score"))
        ratios[e] = None if a is None or p is None or p <= 0 else a / p
    vals = list(ratios.values())
    score = None if any(v is None for v in vals) else min(vals)
    objs = []
    for per in zip(*(runs[e]["objects"] for e in engines), strict=True):
        objs.append(min(per, key=lambda o: _finite(o.get("mean_lift_height")) or 0.0))
    mins = [_finite(runs[e].get("minimum")) for e in engines]
    means = [_finite(runs[e].get("mean")) for e in engines]
    return json_safe(
        {
            "score": score,
            "mean": None if None in means else min(means),
            "minimum": None if None in mins else min(mins),
            "valid": all(runs[e].get("valid") for e in engines),
            "n_invalid": sum(int(runs[e].get("n_invalid") or 0) for e in engines),
            "objects": objs,
            "wall_time_s": sum(float(runs[e].get("wall_time_s") or 0.0) for e in engines),
            "engines": {
                e: {
                    "score": runs[e].get("score"),
                    "paper": paper[e].get("score"),
                    "ratio": ratios[e],
                    "objects": [
                        {
                            "object": o["object"],
                            "mean_lift_height": o["mean_lift_height"],
                            "outcomes": o["outcomes"],
                        }
                        for o in runs[e]["objects"]
                    ],
                }
                for e in engines
            },
        }
    )


def _write_cache(study: Any, attr: str, settings: RescoreSettings, cache: Mapping[str, Any]) -> None:
    import warnings

    try:
        study.set_user_attr(attr, {"settings": settings.key_dict(), "designs": dict(cache)})
    except Exception as e:  # noqa: BLE001 - a read-only storage still shows the result
        warnings.warn(f"could not cache the re-scoring in the study ({type(e).__name__}: {e})", stacklevel=3)
