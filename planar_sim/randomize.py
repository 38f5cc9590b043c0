"""Domain randomization of a grasp trial: what the design does not control, drawn from the trial's seed.

A :class:`Randomization` holds ranges for the contact frictions (all together or
per pair), the object's mass and its placement; :meth:`Randomization.draw`
draws one trial's values from a :class:`numpy.random.SeedSequence`, and
:meth:`Randomization.apply` turns them into that trial's protocol and object
through the typed methods :meth:`TrialProtocol.scale_friction`,
:meth:`TrialProtocol.shift_placement` and :meth:`ObjectSpec.scale_mass`.
The robust study objective uses :data:`ROBUST_RANDOMIZATION`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from tendon_model.errors import ProtocolError, UnknownKeyError

from .objects import ObjectSpec, parse_object
from .protocol import TrialProtocol

__all__ = ["ROBUST_RANDOMIZATION", "Randomization", "apply_randomization"]


def _check_range(name: str, r: tuple[float, float] | None, lo: float, hi: float) -> None:
    if r is None:
        return
    if len(r) != 2 or not all(math.isfinite(float(v)) for v in r):
        raise ProtocolError(name, r, "must be a (low, high) pair of finite numbers")
    a, b = float(r[0]), float(r[1])
    if not a <= b:
        raise ProtocolError(name, r, f"low <= high must hold, but got (low={a}, high={b})")
    if a < lo or b > hi:
        raise ProtocolError(name, r, f"must lie inside [{lo}, {hi}]")


#: Randomization ranges in the order their uniforms are drawn (one uniform each, always).
#: New ranges go at the end, so the draws of the older ones stay what they were.
_DRAW_ORDER: tuple[str, ...] = (
    "friction_scale",
    "mass_scale",
    "placement_offset",
    "friction_belt_scale",
    "friction_finger_scale",
    "friction_ground_scale",
)

#: Per-pair friction factor -> the ``TrialProtocol`` coefficient it multiplies.
_FRICTION_PAIRS: dict[str, str] = {
    "friction_belt_scale": "friction_belt",
    "friction_finger_scale": "friction_finger",
    "friction_ground_scale": "friction_ground",
}


@dataclass(frozen=True)
class Randomization:
    """Domain randomization of a trial: ranges drawn uniformly, per trial, from its seed.

    Every range is ``(low, high)``; ``None`` leaves that quantity at the
    protocol's (or the object's) value. Each trial draws one uniform per
    range, always all six and always in the same order (``friction_scale``,
    ``mass_scale``, ``placement_offset``, ``friction_belt_scale``,
    ``friction_finger_scale``, ``friction_ground_scale``) from the trial's
    seed sequence, so adding or removing one range never shifts another's draw.

    Parameters
    ----------
    friction_scale : (float, float), optional
        Factor on all three friction coefficients of the protocol together
        (``friction_belt``, ``friction_finger``, ``friction_ground``),
        dimensionless, > 0. Multiplies with the per-pair factors below.
    mass_scale : (float, float), optional
        Factor on the object's density (:attr:`planar_sim.objects.ObjectSpec.density`),
        i.e. on its mass, dimensionless, > 0.
    placement_offset : (float, float), optional
        Horizontal offset of the object's start position, m, added to
        :attr:`planar_sim.protocol.TrialProtocol.placement_offset` (0 by
        default; positive towards finger 1), inside [-0.1, 0.1] m.
    friction_belt_scale, friction_finger_scale, friction_ground_scale : (float, float), optional
        Independent factors on ``TrialProtocol.friction_belt`` (belt-object),
        ``friction_finger`` (finger and palm-object) and ``friction_ground``
        (ground-object), dimensionless, > 0.
    """

    friction_scale: tuple[float, float] | None = None
    mass_scale: tuple[float, float] | None = None
    placement_offset: tuple[float, float] | None = None
    friction_belt_scale: tuple[float, float] | None = None
    friction_finger_scale: tuple[float, float] | None = None
    friction_ground_scale: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for name in _DRAW_ORDER:
            r = getattr(self, name)
            if name == "placement_offset":
                _check_range(name, r, -0.1, 0.1)
            else:
                _check_range(name, r, 1e-6, 1e6)
            if r is not None:
                object.__setattr__(self, name, (float(r[0]), float(r[1])))

    @classmethod
    def robust(cls) -> Randomization:
        """The randomization of the robust study objective (:data:`ROBUST_RANDOMIZATION`).

        Each friction pair (belt, finger, ground) independently x0.7..1.3
        (+-30 %), the object's mass x0.8..1.2 (+-20 %), the placement
        -5..+5 mm (-0.005..0.005 m).
        """
        return cls(
            mass_scale=(0.8, 1.2),
            placement_offset=(-0.005, 0.005),
            friction_belt_scale=(0.7, 1.3),
            friction_finger_scale=(0.7, 1.3),
            friction_ground_scale=(0.7, 1.3),
        )

    @property
    def active(self) -> bool:
        """True when at least one range is given."""
        return any(getattr(self, n) is not None for n in _DRAW_ORDER)

    def draw(self, seq: np.random.SeedSequence) -> dict[str, float]:
        """Draw the randomized quantities of one trial from its seed sequence.

        Parameters
        ----------
        seq : numpy.random.SeedSequence
            The trial's randomization seed sequence (:func:`trial_seeds`).

        Returns
        -------
        dict
            The drawn value of every range that is given (factors
            dimensionless, ``placement_offset`` in m), keyed by the range's name.
        """
        u = np.random.default_rng(seq).random(len(_DRAW_ORDER))  # all drawn, used or not
        out = {}
        for name, ui in zip(_DRAW_ORDER, u.tolist(), strict=True):
            r = getattr(self, name)
            if r is not None:
                out[name] = float(r[0] + ui * (r[1] - r[0]))
        return out

    def apply(
        self, protocol: TrialProtocol, obj: str | ObjectSpec, drawn: Mapping[str, float]
    ) -> tuple[TrialProtocol, str | ObjectSpec]:
        """The trial's (protocol, object) with the drawn values applied (see :func:`apply_randomization`)."""
        return apply_randomization(protocol, obj, drawn)

    def to_dict(self) -> dict[str, Any]:
        """The ranges as a JSON-able dict (every field, ``None`` where not randomized)."""
        return {k: (list(v) if v is not None else None) for k, v in dataclasses.asdict(self).items()}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Randomization:
        """The randomization back from :meth:`to_dict`; unknown keys raise."""
        names = [f.name for f in dataclasses.fields(cls)]
        for k in d:
            if k not in names:
                raise UnknownKeyError("randomization range", k, names)
        return cls(**{k: (tuple(v) if v is not None else None) for k, v in d.items()})


#: The robust objective's randomization (:meth:`Randomization.robust`): frictions x0.7..1.3
#: per pair, mass x0.8..1.2, placement +-5 mm.
ROBUST_RANDOMIZATION: Randomization = Randomization.robust()


def apply_randomization(
    protocol: TrialProtocol, obj: str | ObjectSpec, drawn: Mapping[str, float]
) -> tuple[TrialProtocol, str | ObjectSpec]:
    """The protocol and object of one trial with the drawn randomization applied.

    Parameters
    ----------
    protocol : TrialProtocol
        The trial's protocol. Friction factors multiply its ``friction_belt``,
        ``friction_finger`` and ``friction_ground`` (``friction_scale`` all
        three, the per-pair factors one each, the product when both are
        drawn; :meth:`TrialProtocol.scale_friction`); ``placement_offset`` (m)
        is added to its ``placement_offset`` (:meth:`TrialProtocol.shift_placement`).
        The changed protocol is validated again, so a value outside a protocol
        bound raises a :class:`~tendon_model.errors.ProtocolError` naming the field.
    obj : str or ObjectSpec
        The object; ``mass_scale`` multiplies its density
        (:meth:`ObjectSpec.scale_mass`; its name stays the spec string).
    drawn : mapping
        Output of :meth:`Randomization.draw`.

    Returns
    -------
    (TrialProtocol, str or ObjectSpec)
        Unchanged when nothing was drawn.

    Raises
    ------
    UnknownKeyError
        A drawn name that is not a randomization range.
    TypeError
        Something was drawn for a protocol that is not a ``TrialProtocol``.
    """
    if not drawn:
        return protocol, obj
    for k in drawn:
        if k not in _DRAW_ORDER:
            raise UnknownKeyError("randomization range", k, _DRAW_ORDER)
    protocol_keys = [k for k in drawn if k != "mass_scale"]
    if protocol_keys and not isinstance(protocol, TrialProtocol):
        raise TypeError(
            f"protocol must be a planar_sim TrialProtocol to randomize {', '.join(protocol_keys)}, "
            f"got {type(protocol).__name__}"
        )
    factors = {
        field_name: drawn.get(scale_name, 1.0)
        for scale_name, field_name in _FRICTION_PAIRS.items()
        if "friction_scale" in drawn or scale_name in drawn
    }
    if factors:
        protocol = protocol.scale_friction(common=drawn.get("friction_scale", 1.0), **factors)
    if "placement_offset" in drawn:
        protocol = protocol.shift_placement(drawn["placement_offset"])
    if "mass_scale" in drawn:
        obj = parse_object(obj).scale_mass(drawn["mass_scale"])
    return protocol, obj
