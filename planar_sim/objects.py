"""Target objects: boxes, cylinders and convex polygons, from spec strings (SI units).

An object is an :class:`ObjectSpec` (frozen, validated). Wherever crawlergrip
asks for an object it accepts a spec string:

* ``box:WxT`` -- a box W mm wide and T mm thick, lying flat;
* ``cyl:D`` -- a cylinder (a disc in the plane) of diameter D mm;
* ``poly:x1,y1;x2,y2;...`` -- a convex polygon, vertices in mm, counter-clockwise.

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

All three have the same depth (out of plane, default 100 mm, the paper's) and
density (default 500 kg/m^3: the paper gives none), so the mass is
``area * depth * density``. :data:`PAPER_OBJECTS` are the paper's seven.

:func:`check_fits` refuses an object wider than a design's open hand (the
fingertips would start inside it); callers that know both the design and the
object (the command line, before any simulation) call it.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, replace
from typing import Any

from tendon_model.errors import CrawlergripError, UnknownKeyError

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
]

#: Smallest and largest object size (box width/thickness, cylinder diameter, polygon extent), m.
MIN_SIZE: float = 1e-3
MAX_SIZE: float = 1.0
#: Smallest polygon area, m^2 (1 mm^2): below it a polygon is a sliver the contact solver cannot hold.
MIN_AREA: float = MIN_SIZE**2

#: What ``width`` and ``thickness`` are called for each kind, for error messages.
_SIZE_NAMES: dict[str, tuple[str, str]] = {
    "box": ("box width", "box thickness"),
    "cyl": ("cylinder diameter", "cylinder diameter"),
    "poly": ("polygon x extent", "polygon y extent"),
}

#: The kinds of object a spec string can name.
OBJECT_KINDS: tuple[str, ...] = ("box", "cyl", "poly")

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
        Friction coefficient of the object's surface. Pymunk multiplies the two
        coefficients of a contact; the world gives the object 1.0 times this
        value and each other surface its own coefficient, so a pair's friction
        is (belt, finger or ground coefficient) * ``friction``.
    name : str
        The spec string it came from (or a description).
    """

    kind: str
    width: float
    thickness: float
    vertices: tuple[tuple[float, float], ...] = ()
    density: float = 500.0
    depth: float = 0.100
    friction: float = 1.0
    name: str = ""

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
            _check_convex_ccw(self.vertices)
        if not self.name:
            object.__setattr__(self, "name", self.spec())

    def spec(self) -> str:
        """The spec string of this object (mm)."""
        if self.kind == "box":
            return f"box:{_mm(self.width)}x{_mm(self.thickness)}"
        if self.kind == "cyl":
            return f"cyl:{_mm(self.width)}"
        return "poly:" + ";".join(f"{_mm(x)},{_mm(y)}" for x, y in self.vertices)

    @property
    def area(self) -> float:
        """In-plane area of the shape Pymunk collides with, m^2 (a polygon: its convex hull)."""
        if self.kind == "box":
            return self.width * self.thickness
        if self.kind == "cyl":
            return math.pi * self.width**2 / 4
        return _poly_area(_convex_hull(self.vertices))

    @property
    def mass(self) -> float:
        """``area * depth * density``, kg."""
        return self.area * self.depth * self.density

    def outline(self) -> list[tuple[float, float]]:
        """Vertices of the object in its body frame (origin at the centroid), m.

        A cylinder is returned as a 48-gon (for drawing only).
        """
        if self.kind == "box":
            w, t = self.width / 2, self.thickness / 2
            return [(-w, -t), (w, -t), (w, t), (-w, t)]
        if self.kind == "cyl":
            r = self.width / 2
            return [
                (r * math.cos(2 * math.pi * k / 48), r * math.sin(2 * math.pi * k / 48)) for k in range(48)
            ]
        cx, cy = _poly_centroid(self.vertices)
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
        """Fields as a JSON-friendly dict (SI)."""
        return {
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
        )


def _mm(v: float) -> str:
    return f"{v * 1e3:.6g}"


def _poly_area(vs: tuple[tuple[float, float], ...]) -> float:
    return 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(vs, vs[1:] + vs[:1], strict=False))


def _poly_centroid(vs: tuple[tuple[float, float], ...]) -> tuple[float, float]:
    a = _poly_area(vs)
    cx = cy = 0.0
    for (x0, y0), (x1, y1) in zip(vs, vs[1:] + vs[:1], strict=False):
        c = x0 * y1 - x1 * y0
        cx += (x0 + x1) * c
        cy += (y0 + y1) * c
    return cx / (6 * a), cy / (6 * a)


def _convex_hull(vs: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
    """Convex hull of points, counter-clockwise (Andrew's monotone chain), as Pymunk builds its polygons."""
    pts = sorted(set(vs))
    if len(pts) < 3:
        return tuple(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    upper: list[tuple[float, float]] = []
    for q in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    return tuple(lower[:-1] + upper[:-1])


def _segments_cross(p1, p2, q1, q2) -> bool:
    """Whether the closed segments p1-p2 and q1-q2 share a point."""

    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return (v > 0) - (v < 0)

    def on(a, b, c):  # c on segment a-b, given collinear
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    o1, o2, o3, o4 = orient(p1, p2, q1), orient(p1, p2, q2), orient(q1, q2, p1), orient(q1, q2, p2)
    if o1 != o2 and o3 != o4:
        return True
    return (
        (o1 == 0 and on(p1, p2, q1))
        or (o2 == 0 and on(p1, p2, q2))
        or (o3 == 0 and on(q1, q2, p1))
        or (o4 == 0 and on(q1, q2, p2))
    )


def _xy(v: tuple[float, float]) -> str:
    return f"({v[0] * 1e3:.6g}, {v[1] * 1e3:.6g}) mm"


def _check_convex_ccw(vs: tuple[tuple[float, float], ...]) -> None:
    """Refuse anything but a simple convex counter-clockwise polygon of non-negligible area."""
    if len(vs) < 3:
        raise CrawlergripError(f"polygon needs at least 3 vertices, got {len(vs)}")
    n = len(vs)
    seen: dict[tuple[float, float], int] = {}
    for i, v in enumerate(vs):
        if v in seen:
            raise CrawlergripError(
                f"polygon vertex {i} {_xy(v)} repeats vertex {seen[v]}: a polygon must be simple "
                "(each vertex once, one winding)"
            )
        seen[v] = i
    for i in range(n):  # non-adjacent edges must not meet
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            if _segments_cross(vs[i], vs[(i + 1) % n], vs[j], vs[(j + 1) % n]):
                raise CrawlergripError(
                    f"polygon edges {i} and {j} cross (near {_xy(vs[j])}): a polygon must be simple, "
                    "not self-intersecting"
                )
    for i in range(n):
        (x0, y0), (x1, y1), (x2, y2) = vs[i], vs[(i + 1) % n], vs[(i + 2) % n]
        cross = (x1 - x0) * (y2 - y1) - (y1 - y0) * (x2 - x1)
        if cross <= 0:
            raise CrawlergripError(
                f"polygon must be convex with vertices counter-clockwise; the turn at vertex {(i + 1) % n} "
                f"({x1 * 1e3:.6g}, {y1 * 1e3:.6g}) mm is {'clockwise' if cross < 0 else 'straight'}"
            )
    turning = 0.0
    for i in range(n):
        (x0, y0), (x1, y1), (x2, y2) = vs[i], vs[(i + 1) % n], vs[(i + 2) % n]
        turning += math.atan2(
            (x1 - x0) * (y2 - y1) - (y1 - y0) * (x2 - x1), (x1 - x0) * (x2 - x1) + (y1 - y0) * (y2 - y1)
        )
    windings = round(turning / (2 * math.pi))
    if windings != 1:
        raise CrawlergripError(f"polygon winds {windings} times around its centre; a polygon must wind once")
    area = _poly_area(vs)
    if area < MIN_AREA:
        raise CrawlergripError(
            f"polygon area {area * 1e6:.3g} mm^2 is below {MIN_AREA * 1e6:g} mm^2 (almost no area)"
        )


def _number(text: str, what: str, spec: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise CrawlergripError(f"object spec {spec!r}: {what} {text!r} is not a number") from None
    if not math.isfinite(v):
        raise CrawlergripError(f"object spec {spec!r}: {what} must be finite")
    return v


def parse_object(
    spec: str | ObjectSpec, *, density: float = 500.0, depth: float = 0.100, friction: float = 1.0
) -> ObjectSpec:
    """An :class:`ObjectSpec` from a spec string (mm) or an existing spec.

    Parameters
    ----------
    spec : str or ObjectSpec
        ``"box:WxT"``, ``"cyl:D"`` or ``"poly:x1,y1;x2,y2;..."`` in mm (polygon
        convex, counter-clockwise). An ObjectSpec is returned unchanged.
    density : float, optional
        kg/m^3 (paper objects: 500).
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
    kind, sep, body = s.partition(":")
    kind = kind.strip().lower()
    if not sep:
        raise CrawlergripError(
            f"object spec {spec!r} must look like 'box:WxT', 'cyl:D' or 'poly:x1,y1;x2,y2;...' (mm); "
            f"paper objects: {', '.join(PAPER_OBJECTS)}"
        )
    if kind not in OBJECT_KINDS:
        raise UnknownKeyError("object kind", kind, OBJECT_KINDS)
    common = dict(density=density, depth=depth, friction=friction, name=s)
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
    _check_convex_ccw(vs)
    xs, ys = [p[0] for p in vs], [p[1] for p in vs]
    return ObjectSpec("poly", max(xs) - min(xs), max(ys) - min(ys), vs, **common)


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
