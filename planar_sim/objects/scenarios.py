"""The prototype's experiments (Ko 2020, section V) and the named object sets of ``--objects``."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from .spec import PAPER_OBJECTS, ObjectSpec, parse_object

__all__ = [
    "PROTOTYPE_EXPERIMENTS",
    "PrototypeExperiment",
    "SCENARIO_SETS",
    "scenario_objects",
    "prototype_experiment",
]


@dataclass(frozen=True)
class PrototypeExperiment:
    """One experiment of the paper's prototype (Ko 2020, section V) and the object standing for it.

    Attributes
    ----------
    name : str
        Short name (``rubber_sheet``, ...).
    spec : str
        The object spec string simulated (mm, ``@material``).
    paper_outcome : str
        What the hardware did, in the trial's outcome words (``power``, ``pinch``, ...).
    paper : str
        What the paper says, in a few words, and where.
    reading : str
        The dimensions and material chosen here and why (the paper gives few).
    """

    name: str
    spec: str
    paper_outcome: str
    paper: str
    reading: str


#: The prototype's experiments that the trial protocol can express (Ko 2020, section V,
#: Figs. 8-10), each with its object and the paper's outcome. The fifth, sheets picked from
#: the top (cloth, a plastic bag, a napkin, paper; Fig. 10), is not here: the protocol
#: always approaches from the side with the fingertips 1 mm above the ground and closes
#: on an object lying flat; a top approach that pinches a crumpled fold of a sheet
#: thinner than 1 mm needs another approach and cloth-like objects (see docs/simulation.md).
PROTOTYPE_EXPERIMENTS: tuple[PrototypeExperiment, ...] = (
    PrototypeExperiment(
        "rubber_sheet",
        "sheet:150x3@rubber",
        "power",
        "'successfully picked a 3-mm-thick rubber sheet' (Fig. 8 top; also with the Panda arm, Fig. 9: "
        "'easily picked'); the abstract: 'power-grasped a thin sheet'",
        "3 mm as in the paper; 150 mm long (the paper's widest box), 100 mm deep (the paper's object "
        "depth); flexible, rubber (E = 4 MPa, 1200 kg/m^3)",
    ),
    PrototypeExperiment(
        "softcover_book",
        "box:150x15@paper",
        "power",
        "'the gripper lifted a softcover book' (Fig. 8 middle); the abstract: 'power-grasped ... a "
        "softcover book'",
        "a 15 mm paper block (about 250 pages), grasped across its 150 mm width; rigid (a book does bend, "
        "but its pages slide on each other, so a monolithic sheet of paper's modulus would be far too "
        "stiff and a loose stack is not modelled); paper's density and frictions",
    ),
    PrototypeExperiment(
        "lying_cylinder",
        "cyl:50@abs",
        "power",
        "'the crawler lifted the cylinder lying on the surface to end up with a power grasp' (Fig. 8 "
        "bottom left)",
        "a 50 mm plastic cylinder (bottle-sized; the issue found 25-60 mm pinched, never drawn in); "
        "solid ABS, 1050 kg/m^3",
    ),
    PrototypeExperiment(
        "small_object",
        "box:30x30@wood",
        "power",
        "'It can also envelop grasp small-sized objects' (Fig. 8 bottom right)",
        "a 30 mm wooden block, small against the 150 mm aperture, to be enveloped (PPs or palm touching)",
    ),
)

#: Named object sets for ``--objects``: the paper's seven and the prototype's experiments.
SCENARIO_SETS: dict[str, tuple[str, ...]] = {
    "paper": PAPER_OBJECTS,
    "prototype": tuple(e.spec for e in PROTOTYPE_EXPERIMENTS),
}


def scenario_objects(items: str | Sequence[str]) -> list[str]:
    """Object spec strings with the names of :data:`SCENARIO_SETS` expanded in place.

    Parameters
    ----------
    items : str or sequence of str
        A comma-separated list or a sequence of spec strings and set names
        (``"prototype"``, ``"paper,cyl:40@steel"``).

    Returns
    -------
    list of str
        The specs, in order (a set name becomes its objects).
    """
    parts = items.split(",") if isinstance(items, str) else list(items)
    out: list[str] = []
    for p in parts:
        if not isinstance(p, str):
            out.append(p)
            continue
        p = p.strip()
        if not p:
            continue
        out.extend(SCENARIO_SETS.get(p.lower(), (p,)))
    return out


def prototype_experiment(spec: str | ObjectSpec) -> PrototypeExperiment | None:
    """The :data:`PROTOTYPE_EXPERIMENTS` entry whose object is ``spec`` (compared parsed), or None."""
    o = parse_object(spec)
    for e in PROTOTYPE_EXPERIMENTS:
        if parse_object(e.spec).spec() == o.spec():
            return e
    return None
