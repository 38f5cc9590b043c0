"""Behaviour that a refactoring must not change: trial fingerprints, scores and ``--json`` outputs.

:func:`collect` runs every CLI command that has ``--json`` on small, seeded inputs, plus
trial fingerprints and design scores through the Python API, and returns one JSON-able
dict with the volatile parts removed (wall times, versions, machine paths).
``golden.json`` next to this file holds what :func:`collect` returned before the
clean-up of ``analysis/`` (issue 15); ``tests/integration/test_golden_outputs.py``
compares today's output against it.

Re-record only on purpose, after a change that is meant to change physics or output::

    python tests/integration/golden/outputs.py --record

and say in the commit why the recorded values changed.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
GOLDEN = HERE / "golden.json"
REPO = HERE.parents[2]

#: Keys whose values depend on the machine, the clock or the installed versions.
VOLATILE_KEYS = {
    "wall_time",
    "wall_time_s",
    "elapsed",
    "elapsed_s",
    "build_time",
    "build_seconds",
    "seconds",
    "duration",
    "duration_s",
    "versions",
    "created",
    "datetime_start",
    "datetime_complete",
    "timestamp",
    "started",
    "finished",
    "host",
    "hostname",
    "pid",
    "python",
    "platform",
    "trials_per_hour",
    "rate",
}


#: Keys added to results after the record, with the value every recorded (Pymunk) output has:
#: dropped when they hold it, so the record still proves that nothing simulated has changed
#: (0.4 named the engine of a trial and a study's engines; the record's are all Pymunk's alone).
ADDED_DEFAULTS = {"engine": "pymunk", "engine_settings": {}, "engines": None}


def _without_added_defaults(d: dict) -> dict:
    return {k: v for k, v in d.items() if not (k in ADDED_DEFAULTS and v == ADDED_DEFAULTS[k])}


def _scrub(value: Any, tmp: str) -> Any:
    """Drop volatile keys (and added keys at their defaults); replace the temporary folder's path."""
    if isinstance(value, dict):
        value = _without_added_defaults(value)
        return {k: _scrub(v, tmp) for k, v in value.items() if k not in VOLATILE_KEYS}
    if isinstance(value, list):
        return [_scrub(v, tmp) for v in value]
    if isinstance(value, str):
        return value.replace(tmp, "<tmp>").replace(str(REPO), "<repo>")
    return value


def _digest(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, allow_nan=True).encode()).hexdigest()


def _cli(args: list[str], tmp: str) -> Any:
    env = {**os.environ, "CRAWLERGRIP_NO_PROGRESS": "1", "PYTHONHASHSEED": "0"}
    proc = subprocess.run(
        [sys.executable, "-m", "analysis", *args],
        capture_output=True,
        text=True,
        cwd=tmp,
        env=env,
        timeout=900,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"crawlergrip {' '.join(args)} exited {proc.returncode}: {proc.stderr[-2000:]}")
    return _scrub(json.loads(proc.stdout), tmp)


def _trials() -> dict[str, Any]:
    from planar_sim import TrialProtocol, run_trial
    from tendon_model import DESIGN_SPACE, GripperDesign

    designs = {"paper": GripperDesign.paper_optimum()}
    for i, x in enumerate(DESIGN_SPACE.sample(4, seed=11)[:3]):
        designs[f"sobol{i}"] = GripperDesign.from_vector(x)
    objects = ["box:50x10", "box:50x30", "box:150x10", "box:150x30", "cyl:8", "cyl:20", "cyl:80"]
    out: dict[str, Any] = {}
    for name, design in designs.items():
        for obj in objects if name == "paper" else objects[::3]:
            for seed in (0, 1):
                try:
                    r = run_trial(design, obj, seed=seed, protocol=TrialProtocol())
                except Exception as exc:  # wider than the hand etc.: the refusal is behaviour too
                    out[f"{name}/{obj}/{seed}"] = {"error": type(exc).__name__}
                    continue
                fp = r.fingerprint()
                fp.pop("versions")  # the package versions are not behaviour (see VOLATILE_KEYS)
                fp = _without_added_defaults(fp)
                out[f"{name}/{obj}/{seed}"] = {
                    "sha256": _digest(fp),
                    "outcome": r.outcome,
                    "lift_height": r.lift_height,
                    "ended_by": r.ended_by,
                }
    return out


def _scores() -> dict[str, Any]:
    import analysis
    from tendon_model import GripperDesign

    score_design, randomization = analysis.score_design, analysis.Randomization

    paper = GripperDesign.paper_optimum()
    plain = score_design(paper, trials=4, seed=0, workers=1)
    robust = score_design(
        paper,
        ["box:50x10", "box:150x30", "cyl:20"],
        trials=2,
        seed=5,
        workers=1,
        randomize=randomization.robust(),
    )
    return {"plain": _scrub(plain.to_dict(), "\0"), "robust": _scrub(robust.to_dict(), "\0")}


def collect() -> dict[str, Any]:
    """Run everything once and return the scrubbed results (takes about a minute)."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = os.path.realpath(tmp)
        from tendon_model.design import GripperDesign, save_design

        save_design(GripperDesign.paper_optimum(), os.path.join(tmp, "paper.toml"))
        journal = f"journal:{os.path.join(tmp, 'g.journal')}"
        journal_sim = f"journal:{os.path.join(tmp, 'gs.journal')}"
        fric = str(REPO / "examples" / "friction" / "fig7_illustrative.csv")
        cli = {
            "design show": ["design", "show", "--json"],
            "design check": ["design", "check", "--design", "paper.toml", "--json"],
            "statics": ["statics", "--json"],
            "statics 60N": ["statics", "--tension", "60", "--json"],
            "simulate box:50x10": ["simulate", "--object", "box:50x10", "--seed", "0", "--json"],
            "simulate cyl:20": ["simulate", "--object", "cyl:20", "--seed", "3", "--json"],
            "score": ["score", "--objects", "box:50x10,cyl:20", "--trials", "2", "--workers", "1", "--json"],
            "screen": ["screen", "--samples", "256", "--workers", "1", "--json"],
            "sensitivity local": ["sensitivity", "--method", "local", "--json"],
            "sensitivity sobol": ["sensitivity", "--method", "sobol", "--samples", "64", "--json"],
            "sensitivity morris": ["sensitivity", "--method", "morris", "--samples", "8", "--json"],
            "sensitivity friction": ["sensitivity", "--method", "friction", "--json"],
            "optimize analytic": [
                "optimize", "--study", "ga", "--storage", journal, "--trials", "6", "--workers", "1",
                "--objective", "analytic", "--enqueue-paper", "--json", "--quiet",
            ],
            "optimize simulation": [
                "optimize", "--study", "gs", "--storage", journal_sim, "--trials", "3", "--workers", "1",
                "--objects", "box:50x10", "--trials-per-object", "1", "--json", "--quiet",
            ],
            "study show": [
                "study", "show", "--study", "ga", "--storage", journal, "--json", "--no-rescore",
                "--importance", "none", "--n-boot", "20",
            ],
            "calibrate": ["calibrate", "--measurements", fric, "--fit", "mu_t", "--json"],
        }  # fmt: skip
        results: dict[str, Any] = {"cli": {}}
        for name, args in cli.items():
            results["cli"][name] = _cli(args, tmp)
        results["trials"] = _trials()
        results["scores"] = _scores()
        return results


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--record", action="store_true", help=f"write {GOLDEN.name}")
    args = p.parse_args()
    res = collect()
    text = json.dumps(res, indent=1, sort_keys=True, allow_nan=True)
    if args.record:
        tmp = GOLDEN.with_suffix(".json.tmp")
        tmp.write_text(text + "\n")
        tmp.replace(GOLDEN)
        print(f"wrote {GOLDEN}")
    else:
        print(text)


if __name__ == "__main__":
    main()
