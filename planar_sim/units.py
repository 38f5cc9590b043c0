"""The simulator's units: Pymunk's millimetres, grams and seconds against the SI of the public API.

Pymunk works in millimetres, grams and seconds (in metres the default
collision slop of 0.1 lets a resting 10 mm box sink 2 mm; in mm it sinks
0.1 mm); the engines' state and load contract (:mod:`planar_sim.engine`) is in
these units. 1 m = 1e3 mm, 1 kg = 1e3 g, 1 N = 1e6 g mm/s^2, 1 N m = 1e9 g mm^2/s^2.
"""

from __future__ import annotations

__all__ = ["MM", "KG", "NEWTON", "NEWTON_METRE", "GRAVITY"]

MM: float = 1e3
"""mm per m."""
KG: float = 1e3
"""g per kg."""
NEWTON: float = 1e6
"""g mm/s^2 per N."""
NEWTON_METRE: float = 1e9
"""g mm^2/s^2 per N m."""
GRAVITY: float = 9.81
"""m/s^2."""
