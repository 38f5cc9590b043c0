"""The engines of a trial built from their settings: the one place that knows every engine.

:mod:`planar_sim.engine` is the contract and the settings and imports no engine; each
engine's module imports it (:mod:`planar_sim.world` for Pymunk, :mod:`planar_sim.mujoco_world`
for MuJoCo). :func:`build_engine` imports them (MuJoCo only when asked for: the package is
optional), so the arrows point one way: trial -> engines -> world/mujoco_world -> engine.
"""

from __future__ import annotations

from tendon_model.design import GripperDesign
from tendon_model.errors import UnknownKeyError

from .engine import ENGINES, Engine, EngineSettings, MujocoSettings, PymunkSettings
from .objects import ObjectSpec
from .protocol import TrialProtocol
from .world import PymunkEngine

__all__ = ["build_engine"]


def build_engine(
    settings: EngineSettings, design: GripperDesign, obj: ObjectSpec, protocol: TrialProtocol
) -> Engine:
    """The world of one trial of ``design`` on ``obj`` under ``protocol`` in the engine of ``settings``.

    Parameters
    ----------
    settings : EngineSettings
        :class:`~planar_sim.engine.PymunkSettings` or :class:`~planar_sim.engine.MujocoSettings`
        (:func:`planar_sim.engine.engine_settings` makes them from a name).
    design : GripperDesign
        The hand (SI).
    obj : ObjectSpec
        The object (SI).
    protocol : TrialProtocol
        How the trial runs.

    Returns
    -------
    Engine

    Raises
    ------
    UnknownKeyError
        Settings of no known engine.
    """
    if isinstance(settings, MujocoSettings):
        from .mujoco_world import MujocoEngine  # the mujoco extra: imported only for a MuJoCo trial

        return MujocoEngine(design, obj, protocol, settings)
    if isinstance(settings, PymunkSettings):
        return PymunkEngine(design, obj, protocol)
    raise UnknownKeyError("engine", getattr(settings, "name", type(settings).__name__), tuple(ENGINES))
