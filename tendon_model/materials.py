"""Named object materials: density, friction against the hand and the ground, Young's modulus (SI).

A :class:`Material` is what an object is made of, as far as a grasp trial
cares: its density, its friction coefficient against the crawler's belt, the
fingers (and palm) and the ground, and, for flexible sheets, its Young's
modulus. :data:`MATERIALS` holds the named ones; an object spec names one
after an ``@`` (``box:150x3@rubber``, see :mod:`planar_sim.objects`).

The ``default`` material is the project's object of versions 0.1-0.3:
500 kg/m^3 and the protocol's coefficients (belt 1.0, fingers 0.5, ground
0.5; docs/model.md, "Values the paper does not give"). Nothing of an object of the
default material changes with this module.

The other values are handbook values: one representative number picked from
the published range of each quantity, with the range and its source on each
entry below. Friction coefficients are dry static coefficients at room
temperature, and of all the values the least certain (a factor of 1.5 either
way is common between sources and between samples of "the same" pair); the
counterparts are a rubber-like conveyor belt (the crawler), 3D-printed PLA
(the fingers and palm) and a wooden or laminate table top (the ground).
Sources, cited by the short names used below:

* *Callister*: W. D. Callister, D. G. Rethwisch, *Materials Science and
  Engineering: An Introduction*, Wiley, appendix B (room-temperature density
  and modulus of elasticity of engineering materials).
* *Wood Handbook*: USDA Forest Products Laboratory, *Wood Handbook: Wood as
  an Engineering Material*, FPL-GTR-190 (2010), ch. 4-5 (specific gravity and
  modulus of elasticity of clear wood along the grain).
* *Marks*: E. A. Avallone, T. Baumeister, A. M. Sadegh, *Marks' Standard
  Handbook for Mechanical Engineers*, McGraw-Hill, section 3.2 (coefficients
  of static friction of dry material pairs).
* *Gent*: A. N. Gent, "On the relation between indentation hardness and
  Young's modulus", *Trans. IRI* 34 (1958): a Shore A 60 rubber has a Young's
  modulus of about 4 MPa.
* *Paper*: R. E. Mark (ed.), *Handbook of Physical and Mechanical Testing of
  Paper and Paperboard*, Marcel Dekker (1983): apparent density and tensile
  (in-plane) modulus of printing papers and paperboards.

The numbers of the table are in :data:`MATERIALS`; ``docs/simulation.md``
prints it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .errors import CrawlergripError, UnknownKeyError

__all__ = ["Material", "MATERIALS", "DEFAULT_MATERIAL", "material", "material_names"]


@dataclass(frozen=True)
class Material:
    """One object material (SI).

    Parameters
    ----------
    name : str
        Its key in :data:`MATERIALS`.
    density : float
        kg/m^3.
    mu_belt : float
        Friction coefficient against the crawler's belt (dimensionless).
    mu_finger : float
        Friction coefficient against the fingers and the palm (3D-printed PLA).
    mu_ground : float
        Friction coefficient against the ground (a table top).
    youngs_modulus : float or None
        Young's modulus, Pa, for flexible sheets; None: the material cannot be
        a sheet (the default material, which has no stiffness of its own).
    description : str
        What it stands for, and the sources of its values.
    """

    name: str
    density: float
    mu_belt: float
    mu_finger: float
    mu_ground: float
    youngs_modulus: float | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if not (isinstance(self.density, (int, float)) and math.isfinite(self.density) and self.density > 0):
            raise CrawlergripError(f"material {self.name!r}: density={self.density!r} must be > 0 kg/m^3")
        for f in ("mu_belt", "mu_finger", "mu_ground"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 <= v <= 10):
                raise CrawlergripError(f"material {self.name!r}: {f}={v!r} must be in [0, 10]")
        E = self.youngs_modulus
        if E is not None and not (isinstance(E, (int, float)) and math.isfinite(E) and E > 0):
            raise CrawlergripError(f"material {self.name!r}: youngs_modulus={E!r} must be None or > 0 Pa")

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-friendly dict (SI), without the description."""
        return {
            "name": self.name,
            "density": self.density,
            "mu_belt": self.mu_belt,
            "mu_finger": self.mu_finger,
            "mu_ground": self.mu_ground,
            "youngs_modulus": self.youngs_modulus,
        }


#: The project's object material of versions 0.1-0.3 (the protocol's defaults).
DEFAULT_MATERIAL = Material(
    "default",
    500.0,
    1.0,
    0.5,
    0.5,
    None,
    "the project's default object: density not given by the paper, 500 kg/m^3; the protocol's "
    "coefficients belt 1.0, fingers 0.5, ground 0.5; rigid",
)

#: Named materials. Each value: the pick, then its published range and source.
MATERIALS: dict[str, Material] = {
    m.name: m
    for m in (
        DEFAULT_MATERIAL,
        Material(
            "rubber",
            1200.0,
            1.0,
            0.8,
            0.8,
            4.0e6,
            "sheet rubber (neoprene or filled natural rubber, about Shore A 60). Density 1200 kg/m^3 "
            "(Callister: 920-1300 for elastomers; filled sheet 1100-1500). E = 4 MPa (Gent: Shore A 60; "
            "Callister: 1-10 MPa for elastomers). Friction: rubber on rubber 1.0 and more (Marks: "
            "1.0-1.2), rubber on hard plastic and on wood 0.6-0.9 (Marks), 0.8 picked",
        ),
        Material(
            "paper",
            800.0,
            0.6,
            0.3,
            0.4,
            3.0e9,
            "printing paper and book blocks (80 g/m^2 at 0.1 mm). Density 800 kg/m^3 (Paper: 600-1100). "
            "E = 3 GPa (Paper: 2-6 GPa in the machine direction, 1-3 across it). Friction: paper on "
            "rubber 0.5-0.8, on plastic 0.2-0.4, on wood 0.3-0.5 (Marks; paper-on-paper 0.2-0.4)",
        ),
        Material(
            "cardboard",
            700.0,
            0.6,
            0.35,
            0.4,
            2.0e9,
            "solid paperboard (not corrugated). Density 700 kg/m^3 (Paper: 600-850 for boards). "
            "E = 2 GPa (Paper: 1.5-5 GPa). Friction as paper, slightly rougher: rubber 0.6, plastic "
            "0.35, wood 0.4 (Marks)",
        ),
        Material(
            "wood",
            500.0,
            0.8,
            0.4,
            0.4,
            9.0e9,
            "softwood (pine) along the grain. Density 500 kg/m^3 (Wood Handbook: pines 350-600 at "
            "12% moisture). E = 9 GPa (Wood Handbook: eastern white pine 8.5, loblolly 12.3 GPa). "
            "Friction: wood on rubber 0.7-0.9, on plastic 0.3-0.5, wood on wood 0.25-0.5 (Marks)",
        ),
        Material(
            "abs",
            1050.0,
            0.7,
            0.35,
            0.35,
            2.3e9,
            "ABS (moulded or printed). Density 1050 kg/m^3 (Callister: 1040-1060). E = 2.3 GPa "
            "(Callister: 2.0-2.6). Friction: plastic on rubber 0.6-0.8, plastic on plastic 0.3-0.4, "
            "hard plastic on wood 0.3-0.4 (Marks)",
        ),
        Material(
            "pla",
            1240.0,
            0.7,
            0.35,
            0.35,
            3.5e9,
            "PLA (printed at full infill). Density 1240 kg/m^3 (Callister-type polymer tables: "
            "1210-1250). E = 3.5 GPa (3.0-3.8). Friction as ABS (Marks: plastic pairs)",
        ),
        Material(
            "steel",
            7850.0,
            0.7,
            0.3,
            0.4,
            200.0e9,
            "plain carbon steel. Density 7850 kg/m^3 (Callister: 7850). E = 200 GPa (Callister: 207). "
            "Friction: steel on rubber 0.6-0.8, steel on plastic 0.2-0.45, steel on wood 0.2-0.6 (Marks)",
        ),
    )
}


def material_names() -> tuple[str, ...]:
    """The names of :data:`MATERIALS`, in table order."""
    return tuple(MATERIALS)


def material(name: str | Material) -> Material:
    """A :class:`Material` by name (case-insensitive), or the material itself.

    Parameters
    ----------
    name : str or Material
        A key of :data:`MATERIALS`.

    Returns
    -------
    Material

    Raises
    ------
    UnknownKeyError
        An unknown name; the message lists the valid ones (the command line adds
        "did you mean ..." for a near miss, as for every unknown key).
    """
    if isinstance(name, Material):
        return name
    if not isinstance(name, str):
        raise UnknownKeyError("material", name, material_names())
    key = name.strip().lower()
    if key in MATERIALS:
        return MATERIALS[key]
    raise UnknownKeyError("material", name, material_names())
