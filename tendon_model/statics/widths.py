"""The grasp widths the statics evaluates by default: the paper's object set.

Both the draw-in band (:mod:`tendon_model.statics.crawler`) and the design
metrics (:mod:`tendon_model.statics.metrics`, which re-exports it) use
:data:`METRIC_WIDTHS`.
"""

from __future__ import annotations

__all__ = ["METRIC_WIDTHS"]

#: Grasp widths of the paper's seven objects, m: cylinder diameters 8, 20, 80 mm and
#: box widths 50, 150 mm (boxes lie flat, so a parallel grasp spans their width).
METRIC_WIDTHS: tuple[float, ...] = (0.008, 0.020, 0.050, 0.080, 0.150)
