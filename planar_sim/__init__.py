"""Planar Pymunk simulation of a whole grasp trial of the crawler gripper."""

from __future__ import annotations

from .crawler import SliderLaw, belt_update
from .objects import OBJECT_KINDS, PAPER_OBJECTS, ObjectSpec, paper_objects, parse_object
from .protocol import DISTURBANCE_KINDS, TrialProtocol
from .randomize import ROBUST_RANDOMIZATION, Randomization, apply_randomization
from .result import OUTCOMES, TRACE_FIELDS, TrialResult
from .trial import SimulationError, can_branch, package_versions, run_trial, run_trials
from .world import World, build_world

__all__ = [
    "DISTURBANCE_KINDS",
    "OBJECT_KINDS",
    "OUTCOMES",
    "PAPER_OBJECTS",
    "ROBUST_RANDOMIZATION",
    "TRACE_FIELDS",
    "ObjectSpec",
    "Randomization",
    "SimulationError",
    "SliderLaw",
    "TrialProtocol",
    "TrialResult",
    "World",
    "apply_randomization",
    "belt_update",
    "build_world",
    "can_branch",
    "package_versions",
    "paper_objects",
    "parse_object",
    "run_trial",
    "run_trials",
]
