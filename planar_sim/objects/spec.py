"""Target objects as :class:`ObjectSpec` (frozen, validated, SI) and their spec strings.

The spec-string grammar, the materials, the frictions and the size bounds are
described in :mod:`planar_sim.objects`, which re-exports every name here.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, replace
from typing import Any

from tendon_model.errors import CrawlergripError, ProtocolError, UnknownKeyError
from tendon_model.materials import DEFAULT_MATERIAL, Material, material

from .shapes import MAX_SIZE, MIN_SIZE, check_convex_ccw, convex_hull, poly_area, poly_centroid
from .sheets import MAX_SEGMENTS, default_segments

__all__ = [
    "ObjectSpec",
    "parse_object",
    "PAPER_OBJECTS",
    "paper_objects",
    "check_fits",
    "OBJECT_KINDS",
    "contact_frictions",
    "friction_scales",
]

#: What ``width`` and ``thickness`` are called for each kind, for error messages.
_SIZE_NAMES: dict[str, tuple[str, str]] = {
    "box": ("box width", "box thickness"),
    "cyl": ("cylinder diameter", "cylinder diameter"),
    "poly": ("polygon x extent", "polygon y extent"),
    "sheet": ("sheet length", "sheet thickness"),
}

#: The kinds of object a spec string can name.
OBJECT_KINDS: tuple[str, ...] = ("box", "cyl", "poly", "sheet")

#: The paper's seven objects (Ko 2020, section III-B), as spec strings.
PAPER_OBJECTS: tuple[str, ...] = (
    "box:50x10",
    "box:50x30",
    "box:150x10",
    "box:150x30",
    "cyl:8",
    "cyl:20",
    "cyl:80",
)


@dataclass(frozen=True)
class ObjectSpec:
    """One target object, SI units.

    Parameters
    ----------
    kind : {"box", "cyl", "poly"}
        Shape kind.
    width : float
        Box width or cylinder diameter, m (polygon: its x extent, informative).
    thickness : float
        Box thickness or cylinder diameter, m (polygon: its y extent).
    vertices : tuple of (float, float)
        Polygon vertices, m, counter-clockwise, convex; empty for boxes and cylinders.
    density : float
        kg/m^3.
    depth : float
        Out-of-plane depth, m.
    friction : float
        A factor on every friction coefficient of the object's contacts
        (dimensionless, default 1). A pair's coefficient is the protocol's
        (belt, finger or ground) times the material's ratio
        (:func:`friction_scales`) times ``friction`` (:func:`contact_frictions`).
    name : str
        The spec string it came from (or a description).
    material : str
        Name of its material in :data:`tendon_model.materials.MATERIALS` (``"default"``:
        the project's object of versions 0.1-0.3).
    segments : int
        Sheets: the number of rigid segments of the chain (odd, 3-101; 0 picks
        :func:`default_segments`). Other kinds: 0.
    """

    kind: str
    width: float
    thickness: float
    vertices: tuple[tuple[float, float], ...] = ()
    density: float = 500.0
    depth: float = 0.100
    friction: float = 1.0
    name: str = ""
    material: str = "default"
    segments: int = 0

    def __post_init__(self) -> None:
        if self.kind not in OBJECT_KINDS:
            raise UnknownKeyError("object kind", self.kind, OBJECT_KINDS)
        for f in ("width", "thickness", "density", "depth", "friction"):
            v = getattr(self, f)
            # A bool is not a size (True would be a 1 m box), nor a string a number.
            if isinstance(v, bool) or not isinstance(v, numbers.Real):
                raise CrawlergripError(f"object {f}={v!r} must be a real number, not {type(v).__name__}")
        for f in ("width", "thickness", "density", "depth"):
            v = getattr(self, f)
            if not (math.isfinite(v) and v > 0):
                raise CrawlergripError(f"object {f}={v!r} must be a finite number > 0")
        if not (math.isfinite(self.friction) and self.friction >= 0):
            raise CrawlergripError(f"object friction={self.friction!r} must be a finite number >= 0")
        for f, label in zip(("width", "thickness"), _SIZE_NAMES[self.kind], strict=True):
            v = getattr(self, f)
            if not MIN_SIZE <= v <= MAX_SIZE:
                raise CrawlergripError(
                    f"{label} {v * 1e3:.6g} mm is outside the bounds "
                    f"{MIN_SIZE * 1e3:g} mm <= size <= {MAX_SIZE * 1e3:g} mm (1 m)"
                )
        if self.kind == "poly":
            check_convex_ccw(self.vertices)
        mat = material(self.material)  # an unknown name lists the valid ones
        object.__setattr__(self, "material", mat.name)
        if self.kind == "sheet":
            if mat.youngs_modulus is None:
                raise CrawlergripError(
                    f"a sheet needs a material with a Young's modulus; {mat.name!r} has none "
                    f"(e.g. sheet:{_mm(self.width)}x{_mm(self.thickness)}@rubber)"
                )
            n = self.segments
            if isinstance(n, bool) or not isinstance(n, int):
                raise ProtocolError("segments", n, "an odd integer 3 <= segments <= 101 (0: the default)")
            if n == 0:
                object.__setattr__(self, "segments", default_segments(self))
            elif not (3 <= n <= MAX_SEGMENTS and n % 2 == 1):
                raise ProtocolError("segments", n, "an odd integer 3 <= segments <= 101 (0: the default)")
        elif self.segments != 0:
            raise ProtocolError(
                "segments", self.segments, "segments = 0 for a rigid object (only a sheet has them)"
            )
        if not self.name:
            object.__setattr__(self, "name", self.spec())

    def spec(self) -> str:
        """The spec string of this object (mm), ``@material`` unless the material is the default."""
        if self.kind == "box":
            s = f"box:{_mm(self.width)}x{_mm(self.thickness)}"
        elif self.kind == "cyl":
            s = f"cyl:{_mm(self.width)}"
        elif self.kind == "sheet":
            s = f"sheet:{_mm(self.width)}x{_mm(self.thickness)}"
            if self.segments != default_segments(self):
                s += f"/{self.segments}"
        else:
            s = "poly:" + ";".join(f"{_mm(x)},{_mm(y)}" for x, y in self.vertices)
        return s if self.material == "default" else f"{s}@{self.material}"

    @property
    def material_spec(self) -> Material:
        """The :class:`~tendon_model.materials.Material` of this object."""
        return material(self.material)

    @property
    def area(self) -> float:
        """In-plane area of the shape Pymunk collides with, m^2 (a polygon: its convex hull)."""
        if self.kind in ("box", "sheet"):
            return self.width * self.thickness
        if self.kind == "cyl":
            return math.pi * self.width**2 / 4
        return poly_area(convex_hull(self.vertices))

    @property
    def mass(self) -> float:
        """``area * depth * density``, kg."""
        return self.area * self.depth * self.density

    def outline(self) -> list[tuple[float, float]]:
        """Vertices of the object in its body frame (origin at the centroid), m.

        A cylinder is returned as a 48-gon (for drawing only); a sheet as its flat outline.
        """
        if self.kind in ("box", "sheet"):
            w, t = self.width / 2, self.thickness / 2
            return [(-w, -t), (w, -t), (w, t), (-w, t)]
        if self.kind == "cyl":
            r = self.width / 2
            return [
                (r * math.cos(2 * math.pi * k / 48), r * math.sin(2 * math.pi * k / 48)) for k in range(48)
            ]
        cx, cy = poly_centroid(self.vertices)
        return [(x - cx, y - cy) for x, y in self.vertices]

    def rest_height(self) -> float:
        """Height of the centroid when the object rests on the ground as specified, m."""
        return -min(y for _, y in self.outline()) if self.kind == "poly" else self.thickness / 2

    def top_height(self) -> float:
        """Height of the object's top when resting on the ground, m."""
        return self.rest_height() + max(y for _, y in self.outline())

    def with_(self, **changes: Any) -> ObjectSpec:
        """A copy with fields changed (e.g. ``density=800``), validated again."""
        return replace(self, **changes)

    def scale_mass(self, factor: float) -> ObjectSpec:
        """A copy whose density (and so mass) is multiplied by ``factor`` (dimensionless, > 0)."""
        return replace(self, density=self.density * factor)

    def to_dict(self) -> dict[str, Any]:
        """Fields as a JSON-friendly dict (SI).

        ``material`` (and the material's values) and, for a sheet, ``segments``
        are added only where they are not the default, so that an object of the
        default material is recorded as in versions 0.1-0.3 (and its trials keep
        their fingerprints).
        """
        d: dict[str, Any] = {
            "kind": self.kind,
            "spec": self.spec(),
            "width": self.width,
            "thickness": self.thickness,
            "vertices": [list(v) for v in self.vertices],
            "density": self.density,
            "depth": self.depth,
            "friction": self.friction,
            "mass": self.mass,
        }
        if self.material != "default":
            d["material"] = self.material_spec.to_dict()
        if self.kind == "sheet":
            d["segments"] = self.segments
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ObjectSpec:
        """The object back from :meth:`to_dict` (derived entries such as ``mass`` are ignored)."""
        return cls(
            kind=d["kind"],
            width=d["width"],
            thickness=d["thickness"],
            vertices=tuple(tuple(v) for v in d.get("vertices", ())),
            density=d["density"],
            depth=d["depth"],
            friction=d["friction"],
            name=d.get("spec", ""),
            material=_material_name(d.get("material", "default")),
            segments=int(d.get("segments", 0)),
        )


def _mm(v: float) -> str:
    return f"{v * 1e3:.6g}"


def _number(text: str, what: str, spec: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise CrawlergripError(f"object spec {spec!r}: {what} {text!r} is not a number") from None
    if not math.isfinite(v):
        raise CrawlergripError(f"object spec {spec!r}: {what} must be finite")
    return v


def parse_object(
    spec: str | ObjectSpec, *, density: float | None = None, depth: float = 0.100, friction: float = 1.0
) -> ObjectSpec:
    """An :class:`ObjectSpec` from a spec string (mm) or an existing spec.

    Parameters
    ----------
    spec : str or ObjectSpec
        ``"box:WxT"``, ``"cyl:D"``, ``"poly:x1,y1;x2,y2;..."`` (polygon convex,
        counter-clockwise) or ``"sheet:LxT"`` / ``"sheet:LxT/N"`` in mm, each
        optionally followed by ``@material`` (a name of
        :data:`tendon_model.materials.MATERIALS`). An ObjectSpec is returned unchanged.
    density : float, optional
        kg/m^3; default the material's (the default material and the paper's objects: 500).
    depth : float, optional
        m (paper: 0.1).
    friction : float, optional
        The object's friction coefficient factor (see :class:`ObjectSpec`).

    Returns
    -------
    ObjectSpec

    Raises
    ------
    CrawlergripError
        A malformed spec, saying why; an unknown kind lists the valid ones.
    """
    if isinstance(spec, ObjectSpec):
        return spec
    if not isinstance(spec, str):
        raise CrawlergripError(f"object spec must be a string like 'box:50x10', got {spec!r}")
    s = spec.strip()
    shape_text, at, mat_text = s.partition("@")
    if at and not mat_text.strip():
        raise CrawlergripError(f"object spec {spec!r}: a material name must follow '@' (e.g. @rubber)")
    mat = material(mat_text) if at else DEFAULT_MATERIAL
    kind, sep, body = shape_text.partition(":")
    kind = kind.strip().lower()
    if not sep:
        raise CrawlergripError(
            f"object spec {spec!r} must look like 'box:WxT', 'cyl:D', 'poly:x1,y1;x2,y2;...' or "
            f"'sheet:LxT' (mm), optionally '@material'; paper objects: {', '.join(PAPER_OBJECTS)}"
        )
    if kind not in OBJECT_KINDS:
        raise UnknownKeyError("object kind", kind, OBJECT_KINDS)
    common = dict(
        density=mat.density if density is None else density,
        depth=depth,
        friction=friction,
        name=s,
        material=mat.name,
    )
    if kind == "sheet":
        dims, slash, n_text = body.partition("/")
        parts = dims.lower().split("x")
        if len(parts) != 2:
            raise CrawlergripError(
                f"object spec {spec!r}: a sheet is 'sheet:LxT' or 'sheet:LxT/N' (length x thickness, mm; "
                "N segments)"
            )
        w, t = (_number(p.strip(), n, spec) for p, n in zip(parts, ("length", "thickness"), strict=False))
        if w <= 0 or t <= 0:
            raise CrawlergripError(f"object spec {spec!r}: length and thickness must be > 0 mm")
        n = 0
        if slash:
            try:
                n = int(n_text.strip())
            except ValueError:
                raise CrawlergripError(
                    f"object spec {spec!r}: the segment count {n_text!r} is not an integer"
                ) from None
            if n == 0:
                raise ProtocolError("segments", n, "an odd integer 3 <= segments <= 101")
        return ObjectSpec("sheet", w * 1e-3, t * 1e-3, segments=n, **common)
    if kind == "box":
        parts = body.lower().split("x")
        if len(parts) != 2:
            raise CrawlergripError(f"object spec {spec!r}: a box is 'box:WxT' (width x thickness, mm)")
        w, t = (_number(p.strip(), n, spec) for p, n in zip(parts, ("width", "thickness"), strict=False))
        if w <= 0 or t <= 0:
            raise CrawlergripError(f"object spec {spec!r}: width and thickness must be > 0 mm")
        return ObjectSpec("box", w * 1e-3, t * 1e-3, **common)
    if kind == "cyl":
        d = _number(body.strip(), "diameter", spec)
        if d <= 0:
            raise CrawlergripError(f"object spec {spec!r}: diameter must be > 0 mm")
        return ObjectSpec("cyl", d * 1e-3, d * 1e-3, **common)
    pts = []
    for k, item in enumerate(p for p in body.split(";") if p.strip()):
        xy = item.split(",")
        if len(xy) != 2:
            raise CrawlergripError(f"object spec {spec!r}: vertex {k} {item!r} must be 'x,y' (mm)")
        pts.append(
            (
                _number(xy[0].strip(), f"vertex {k} x", spec) * 1e-3,
                _number(xy[1].strip(), f"vertex {k} y", spec) * 1e-3,
            )
        )
    vs = tuple(pts)
    if len(vs) < 3:
        raise CrawlergripError(f"object spec {spec!r}: a polygon needs at least 3 vertices")
    check_convex_ccw(vs)
    xs, ys = [p[0] for p in vs], [p[1] for p in vs]
    return ObjectSpec("poly", max(xs) - min(xs), max(ys) - min(ys), vs, **common)


def _material_name(m: Any) -> str:
    return m.get("name", "default") if isinstance(m, dict) else str(m)


def friction_scales(obj: ObjectSpec) -> tuple[float, float, float]:
    """Factors of the object's material on the protocol's belt, finger and ground coefficients.

    Each is the material's coefficient over the default material's (belt 1.0,
    fingers 0.5, ground 0.5): exactly 1.0 for the default material.

    Returns
    -------
    (float, float, float)
        Belt, finger (and palm), ground; dimensionless.
    """
    m, d = material(obj.material), DEFAULT_MATERIAL
    return (m.mu_belt / d.mu_belt, m.mu_finger / d.mu_finger, m.mu_ground / d.mu_ground)


def contact_frictions(obj: ObjectSpec, protocol: Any) -> dict[str, float]:
    """The friction coefficient of each contact pair of the object, for any engine.

    Parameters
    ----------
    obj : ObjectSpec
    protocol : TrialProtocol
        Its ``friction_belt``, ``friction_finger``, ``friction_ground``.

    Returns
    -------
    dict
        ``{"belt": ..., "finger": ..., "ground": ...}``: the protocol's coefficient
        times :func:`friction_scales` times ``obj.friction`` (dimensionless).
    """
    sb, sf, sg = friction_scales(obj)
    return {
        "belt": protocol.friction_belt * sb * obj.friction,
        "finger": protocol.friction_finger * sf * obj.friction,
        "ground": protocol.friction_ground * sg * obj.friction,
    }


def paper_objects() -> list[ObjectSpec]:
    """The paper's seven objects as :class:`ObjectSpec` (500 kg/m^3, 100 mm deep)."""
    return [parse_object(s) for s in PAPER_OBJECTS]


def check_fits(design: Any, obj: str | ObjectSpec, hand: str = "the open hand") -> ObjectSpec:
    """Refuse an object wider than a design's open hand.

    The hand starts open above the object, its distal phalanges parallel
    and :func:`tendon_model.kinematics.aperture` apart; an object wider than
    that gap would have the fingertips start inside it.

    Parameters
    ----------
    design : GripperDesign
        The hand (SI).
    obj : str or ObjectSpec
        The object (a spec string in mm, or a spec).
    hand : str
        How the hand is named in the error (e.g. ``"the open hand of every design in the search box"``).

    Returns
    -------
    ObjectSpec
        The parsed object.

    Raises
    ------
    CrawlergripError
        The object's width (box width, cylinder diameter, polygon x extent)
        is larger than the aperture; the message names both widths in mm.
    """
    from tendon_model.kinematics import aperture, initial_pose

    o = parse_object(obj)
    gap = float(aperture(design, initial_pose(design)))
    if o.width > gap:
        raise CrawlergripError(
            f"object {o.name} is {o.width * 1e3:.6g} mm wide, wider than {hand} "
            f"({gap * 1e3:.4g} mm between the distal phalanges): the fingertips would start inside it"
        )
    return o
