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
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from tendon_model.errors import CrawlergripError, ProtocolError, UnknownKeyError
from tendon_model.materials import DEFAULT_MATERIAL, Material, material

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
    "sheet": ("sheet length", "sheet thickness"),
}

#: The kinds of object a spec string can name.
OBJECT_KINDS: tuple[str, ...] = ("box", "cyl", "poly", "sheet")

#: Target segment length of a sheet's default chain, m (:func:`default_segments`).
SHEET_SEGMENT_LENGTH: float = 0.010
#: Damping ratio of a sheet joint's rotary damper, against the joint's own mode
#: (the fastest of the chain; slower bending modes are damped less). Not a
#: material value: it keeps the chain from ringing at the solver's step.
SHEET_DAMPING_RATIO: float = 0.5
#: Largest omega * h of a sheet joint's fastest mode at the default Pymunk step
#: (measured: a clamped chain matches its statics to 1% up to 1.56, is 20% off at 3.1)
#: h = 0.25 ms for the default segment count (Chipmunk's rotary spring is explicit).
_SHEET_OMEGA_H: float = 1.0
_DEFAULT_PHYSICS_DT: float = 2.5e-4
_MAX_SEGMENTS: int = 101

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
            _check_convex_ccw(self.vertices)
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
            elif not (3 <= n <= _MAX_SEGMENTS and n % 2 == 1):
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
        return _poly_area(_convex_hull(self.vertices))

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
    _check_convex_ccw(vs)
    xs, ys = [p[0] for p in vs], [p[1] for p in vs]
    return ObjectSpec("poly", max(xs) - min(xs), max(ys) - min(ys), vs, **common)


def _material_name(m: Any) -> str:
    return m.get("name", "default") if isinstance(m, dict) else str(m)


def default_segments(obj: ObjectSpec) -> int:
    """The default segment count of a sheet: about :data:`SHEET_SEGMENT_LENGTH` each, odd, stable.

    The odd count nearest ``L / SHEET_SEGMENT_LENGTH`` (at least 3), lowered
    (by 2 at a time, not below 3) until the chain's fastest joint mode has
    ``omega * h <= 1`` at the default Pymunk step ``h`` = 0.25 ms
    (:attr:`SheetChain.omega_max`): Chipmunk's rotary spring is explicit, and a
    stiff sheet cut fine would ring. A sheet too stiff even at 3 segments keeps
    3; :func:`planar_sim.world.build_world` then refuses it at the trial's step.

    Parameters
    ----------
    obj : ObjectSpec
        A sheet (its ``segments`` is ignored).

    Returns
    -------
    int
    """
    n = max(3, int(round(obj.width / SHEET_SEGMENT_LENGTH)))
    if n % 2 == 0:
        n += 1 if obj.width / SHEET_SEGMENT_LENGTH >= n else -1
        n = max(3, n)
    n = min(n, _MAX_SEGMENTS)
    while n > 3 and _chain(obj, n).omega_max * _DEFAULT_PHYSICS_DT > _SHEET_OMEGA_H:
        n -= 2
    return n


@dataclass(frozen=True)
class SheetChain:
    """The rigid-segment chain of a flexible sheet (SI), engine-independent.

    Attributes
    ----------
    segments : int
        Number of rigid segments (odd).
    segment_length : float
        ``L / segments``, m.
    bending_stiffness : float
        ``E I = E T^3 / 12 * depth``, N m^2 (the whole depth).
    joint_stiffness : float
        Rotary spring of each of the ``segments - 1`` joints, ``E I / segment_length``, N m/rad.
    joint_damping : float
        Rotary damper of each joint, ``2 * SHEET_DAMPING_RATIO * sqrt(k * I_c / 4)``, N m s/rad
        (``I_c/4``: the effective inertia of the joint's fastest, alternating mode).
    segment_mass : float
        kg.
    segment_moment : float
        Moment of inertia of one segment about its centre, ``m (l^2 + T^2) / 12``, kg m^2.
    omega_max : float
        Angular frequency of the fastest mode (neighbouring segments turning
        against each other), ``sqrt(4 k / I_c)``, rad/s.
    """

    segments: int
    segment_length: float
    bending_stiffness: float
    joint_stiffness: float
    joint_damping: float
    segment_mass: float
    segment_moment: float
    omega_max: float

    def centres(self, x0: float = 0.0) -> list[float]:
        """x of each segment's centre for a flat sheet centred at ``x0``, m, left to right."""
        L = self.segments * self.segment_length
        return [x0 - L / 2 + (i + 0.5) * self.segment_length for i in range(self.segments)]


def _chain(obj: ObjectSpec, n: int) -> SheetChain:
    E = material(obj.material).youngs_modulus
    if E is None:
        raise CrawlergripError(f"material {obj.material!r} has no Young's modulus: it cannot be a sheet")
    ell = obj.width / n
    EI = E * obj.thickness**3 / 12.0 * obj.depth
    k = EI / ell
    m = obj.mass / n
    I_c = m * (ell**2 + obj.thickness**2) / 12.0
    c = 2.0 * SHEET_DAMPING_RATIO * math.sqrt(k * I_c / 4.0)
    return SheetChain(n, ell, EI, k, c, m, I_c, math.sqrt(4.0 * k / I_c))


def sheet_chain(obj: ObjectSpec) -> SheetChain:
    """The chain a sheet is simulated as (any engine): segments, springs, dampers, masses.

    Parameters
    ----------
    obj : ObjectSpec
        A ``sheet`` object.

    Returns
    -------
    SheetChain

    Raises
    ------
    CrawlergripError
        ``obj`` is not a sheet.
    """
    if obj.kind != "sheet":
        raise CrawlergripError(f"object {obj.name} is a {obj.kind}, not a sheet: it has no chain")
    return _chain(obj, obj.segments)


def cantilever_tip_deflection(
    obj: ObjectSpec, length: float, tip_load: float = 0.0, gravity: float = 9.81
) -> float:
    """Euler-Bernoulli tip deflection of a sheet clamped at one end, small deflections, m.

    ``q L^4 / (8 E I) + P L^3 / (3 E I)`` with ``q = density * g * T * depth``
    (its own weight per unit length, N/m), ``P = tip_load`` (N) and
    ``E I = E T^3 / 12 * depth`` (N m^2): the reference the sheet chain of any
    engine is checked against.

    Parameters
    ----------
    obj : ObjectSpec
        A sheet (its material's Young's modulus, thickness, depth and density).
    length : float
        Free length from the clamp to the tip, m.
    tip_load : float
        Load at the tip, N, downwards.
    gravity : float
        m/s^2 (0: the tip load alone).

    Returns
    -------
    float
        Downward deflection of the tip, m.
    """
    E = material(obj.material).youngs_modulus
    if E is None:
        raise CrawlergripError(f"material {obj.material!r} has no Young's modulus")
    EI = E * obj.thickness**3 / 12.0 * obj.depth
    q = obj.density * gravity * obj.thickness * obj.depth
    return q * length**4 / (8.0 * EI) + tip_load * length**3 / (3.0 * EI)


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
