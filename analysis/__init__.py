"""What users do with the model and the simulator: scores, batches, screening,
sensitivity, studies, reports and the command line."""

from __future__ import annotations

__all__: list[str] = []
