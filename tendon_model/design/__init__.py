"""Design parameters of the crawler gripper, their bounds and their validation.

A design is a :class:`GripperDesign`: a frozen dataclass in SI units holding
the eight optimized parameters of the paper (the vector of its eq. 1, in that
order) and the constants that the paper fixes or leaves open. N designs at
once are a :class:`DesignBatch`, a struct of arrays with the same field names,
which every vectorized function accepts wherever it accepts one design.

The paper's search box (its Table I) is :data:`DESIGN_SPACE`. Designs outside
it but physically meaningful are allowed; :meth:`GripperDesign.in_design_space`
tells whether a design lies inside it.

Units: SI everywhere (m, N, N/m, N m/rad, rad). The "mm convention" used by
:meth:`GripperDesign.from_mm`, :meth:`GripperDesign.to_mm` and design files
writes lengths in mm and linear stiffnesses in N/mm; forces stay in N,
torsional stiffnesses in N m/rad and angles in rad.

Modules: :mod:`.gripper` (one design and its files), :mod:`.batch` (many
designs), :mod:`.space` (the search box), :mod:`.rules` (bounds and
validation), :mod:`.fields` (field groups, mm convention). Every public name
is importable from :mod:`tendon_model.design` itself.
"""

from __future__ import annotations

from .batch import DesignBatch
from .fields import FRICTION_FIELDS, MM_FIELDS, N_PER_MM_FIELDS, OPTIMIZED
from .gripper import NAMED_DESIGNS, GripperDesign, design_from_table, load_design, named_design, save_design
from .rules import UPPER_BOUNDS
from .space import DESIGN_SPACE, DesignSpace

__all__ = [
    "OPTIMIZED",
    "GripperDesign",
    "DesignBatch",
    "DesignSpace",
    "DESIGN_SPACE",
    "MM_FIELDS",
    "N_PER_MM_FIELDS",
    "load_design",
    "design_from_table",
    "save_design",
    "named_design",
    "NAMED_DESIGNS",
    "FRICTION_FIELDS",
    "UPPER_BOUNDS",
]
