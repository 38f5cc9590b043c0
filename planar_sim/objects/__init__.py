"""Target objects: boxes, cylinders and convex polygons, from spec strings (SI units).

An object is an :class:`ObjectSpec` (frozen, validated). Wherever crawlergrip
asks for an object it accepts a spec string:

* ``box:WxT`` -- a box W mm wide and T mm thick, lying flat;
* ``cyl:D`` -- a cylinder (a disc in the plane) of diameter D mm;
* ``poly:x1,y1;x2,y2;...`` -- a convex polygon, vertices in mm, counter-clockwise;
* ``sheet:LxT`` -- a flexible sheet L mm long and T mm thick lying flat, a chain
  of rigid segments joined by rotary springs (see "Flexible sheets" below);
  ``sheet:LxT/N`` sets the number of segments N (odd, >= 3).

Any spec may end in ``@material``, a name of :data:`tendon_model.materials.MATERIALS`
(``box:150x3@rubber``, ``cyl:40@steel``, ``sheet:150x3@rubber``): the object then
has that material's density and frictions. Without it the object is of the
``default`` material, the project's object of versions 0.1-0.3 (500 kg/m^3,
the protocol's coefficients), and nothing about it changed.

A polygon must be simple and convex: at least 3 distinct vertices, every
turn counter-clockwise, no two edges crossing, one winding around its
centre (a pentagram or an outline given twice is refused) and an area of at
least 1 mm^2. Pymunk collides with the convex hull of the vertices it is
given; for such a polygon the hull is the polygon itself, and the mass is
computed from that hull, so the shape that collides and the shape that
weighs are the same.

Every size (box width and thickness, cylinder diameter, polygon x and y
extent) must lie in [:data:`MIN_SIZE`, :data:`MAX_SIZE`] = [1 mm, 1 m]: smaller
objects are below the contact resolution of the world (mm units, 1 mm
clearances), larger ones are far outside any hand of the design space.

All kinds have the same depth (out of plane, default 100 mm, the paper's); the
density is the material's (default 500 kg/m^3: the paper gives none), so the mass is
``area * depth * density``. :data:`PAPER_OBJECTS` are the paper's seven,
:data:`PROTOTYPE_EXPERIMENTS` the prototype's experiments of the paper's section V
(scenario set ``prototype``, :func:`scenario_objects`).

Frictions. The protocol's coefficients (``friction_belt``, ``friction_finger``,
``friction_ground``) are those of the default material. An object of another
material scales each by the ratio of its own coefficient to the default
material's (:func:`contact_frictions`), so under the default protocol the pair
coefficients are the material's own and a randomized protocol scales them alike.

Flexible sheets. A ``sheet`` is a chain of N rigid segments of length
``l = L/N`` (the same box, cut), joined at their ends by pivots with rotary
springs of stiffness ``k = E I / l``, where ``E I = E T^3 / 12 * depth`` is the
sheet's bending stiffness (N m^2, over its whole depth), and rotary dampers
(:func:`sheet_chain`). A joint between segments i and i+1 lumps the bending of
the length ``l`` centred on it (the midpoint rule of ``theta' = M / EI``), so
the chain converges to an Euler-Bernoulli beam as N grows (tested: a clamped
sheet's tip deflection under its own weight and under a tip load). Its pose
for the trial's rules (fall, hold, score, lift-off, the disturbance) is that of
its **middle segment** (N is odd): the segment that starts centred under the
palm.

:func:`check_fits` refuses an object wider than a design's open hand (the
fingertips would start inside it); callers that know both the design and the
object (the command line, before any simulation) call it.

Modules: :mod:`.spec` (:class:`ObjectSpec`, spec strings, frictions, the fit
check), :mod:`.shapes` (size bounds, polygon geometry), :mod:`.sheets` (the
sheet chain), :mod:`.scenarios` (the prototype's experiments, named sets).
Every public name is importable from :mod:`planar_sim.objects` itself.
"""

from __future__ import annotations

from .scenarios import (
    PROTOTYPE_EXPERIMENTS,
    SCENARIO_SETS,
    PrototypeExperiment,
    prototype_experiment,
    scenario_objects,
)
from .shapes import MAX_SIZE, MIN_AREA, MIN_SIZE
from .sheets import (
    SHEET_DAMPING_RATIO,
    SHEET_SEGMENT_LENGTH,
    SheetChain,
    cantilever_tip_deflection,
    default_segments,
    sheet_chain,
)
from .spec import (
    OBJECT_KINDS,
    PAPER_OBJECTS,
    ObjectSpec,
    check_fits,
    contact_frictions,
    friction_scales,
    paper_objects,
    parse_object,
)

__all__ = [
    "ObjectSpec",
    "parse_object",
    "PAPER_OBJECTS",
    "paper_objects",
    "check_fits",
    "OBJECT_KINDS",
    "MIN_SIZE",
    "MAX_SIZE",
    "MIN_AREA",
    "SHEET_SEGMENT_LENGTH",
    "SHEET_DAMPING_RATIO",
    "SheetChain",
    "sheet_chain",
    "default_segments",
    "contact_frictions",
    "friction_scales",
    "cantilever_tip_deflection",
    "PROTOTYPE_EXPERIMENTS",
    "PrototypeExperiment",
    "SCENARIO_SETS",
    "scenario_objects",
    "prototype_experiment",
]
