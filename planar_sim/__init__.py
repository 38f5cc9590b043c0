"""Planar Pymunk simulation of a whole grasp trial of the crawler gripper."""

from __future__ import annotations

__all__: list[str] = []
