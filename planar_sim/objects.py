"""Target objects: boxes, cylinders and convex polygons, from spec strings (SI units).

An object is an :class:`ObjectSpec` (frozen, validated). Wherever crawlergrip
asks for an object it accepts a spec string:

* ``box:WxT`` -- a box W mm wide and T mm thick, lying flat;
* ``cyl:D`` -- a cylinder (a disc in the plane) of diameter D mm;
* ``poly:x1,y1;x2,y2;...`` -- a convex polygon, vertices in mm, counter-clockwise.

Every size (box width and thickness, cylinder diameter, polygon x and y
extent) must lie in [:data:`MIN_SIZE`, :data:`MAX_SIZE`] = [1 mm, 1 m]: smaller
objects are below the contact resolution of the world (mm units, 1 mm
clearances), larger ones are far outside any hand of the design space.

All three have the same depth (out of plane, default 100 mm, the paper's) and
density (default 500 kg/m^3: the paper gives none), so the mass is
``area * depth * density``. :data:`PAPER_OBJECTS` are the paper's seven.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from tendon_model.errors import CrawlergripError, UnknownKeyError

__all__ = [
    "ObjectSpec",
    "parse_object",
    "PAPER_OBJECTS",
    "paper_objects",
    "OBJECT_KINDS",
    "MIN_SIZE",
    "MAX_SIZE",
]

#: Smallest and largest object size (box width/thickness, cylinder diameter, polygon extent), m.
MIN_SIZE: float = 1e-3
MAX_SIZE: float = 1.0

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
        for f in ("width", "thickness", "density", "depth"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise CrawlergripError(f"object {f}={v!r} must be a finite number > 0")
        if not (math.isfinite(self.friction) and self.friction >= 0):
            raise CrawlergripError(f"object friction={self.friction!r} must be >= 0")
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
        """In-plane area, m^2."""
        if self.kind == "box":
            return self.width * self.thickness
        if self.kind == "cyl":
            return math.pi * self.width**2 / 4
        return _poly_area(self.vertices)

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


def _check_convex_ccw(vs: tuple[tuple[float, float], ...]) -> None:
    if len(vs) < 3:
        raise CrawlergripError(f"polygon needs at least 3 vertices, got {len(vs)}")
    n = len(vs)
    for i in range(n):
        (x0, y0), (x1, y1), (x2, y2) = vs[i], vs[(i + 1) % n], vs[(i + 2) % n]
        cross = (x1 - x0) * (y2 - y1) - (y1 - y0) * (x2 - x1)
        if cross <= 0:
            raise CrawlergripError(
                f"polygon must be convex with vertices counter-clockwise; the turn at vertex {(i + 1) % n} "
                f"({x1 * 1e3:.6g}, {y1 * 1e3:.6g}) mm is {'clockwise' if cross < 0 else 'straight'}"
            )
    if _poly_area(vs) <= 0:
        raise CrawlergripError("polygon has no area")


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
