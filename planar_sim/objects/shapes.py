"""Object shape geometry: the size bounds, polygon area, centroid and hull, and the polygon check (SI).

A polygon must be simple and convex (:func:`check_convex_ccw`); Pymunk
collides with the convex hull of the vertices it is given, which for such a
polygon is the polygon itself (:func:`convex_hull`).
"""

from __future__ import annotations

import math

from tendon_model.errors import CrawlergripError

__all__ = [
    "MIN_SIZE",
    "MAX_SIZE",
    "MIN_AREA",
    "poly_area",
    "poly_centroid",
    "convex_hull",
    "check_convex_ccw",
]

#: Smallest and largest object size (box width/thickness, cylinder diameter, polygon extent), m.
MIN_SIZE: float = 1e-3
MAX_SIZE: float = 1.0
#: Smallest polygon area, m^2 (1 mm^2): below it a polygon is a sliver the contact solver cannot hold.
MIN_AREA: float = MIN_SIZE**2


def poly_area(vs: tuple[tuple[float, float], ...]) -> float:
    """Signed area of a polygon (positive counter-clockwise), m^2 for vertices in m."""
    return 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(vs, vs[1:] + vs[:1], strict=False))


def poly_centroid(vs: tuple[tuple[float, float], ...]) -> tuple[float, float]:
    """Centroid of a polygon's area, m for vertices in m."""
    a = poly_area(vs)
    cx = cy = 0.0
    for (x0, y0), (x1, y1) in zip(vs, vs[1:] + vs[:1], strict=False):
        c = x0 * y1 - x1 * y0
        cx += (x0 + x1) * c
        cy += (y0 + y1) * c
    return cx / (6 * a), cy / (6 * a)


def convex_hull(vs: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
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


def check_convex_ccw(vs: tuple[tuple[float, float], ...]) -> None:
    """Refuse anything but a simple convex counter-clockwise polygon of non-negligible area.

    Parameters
    ----------
    vs : tuple of (float, float)
        The vertices, m.

    Raises
    ------
    CrawlergripError
        Fewer than 3 vertices, a repeated vertex, crossing edges, a clockwise
        or straight turn, more than one winding, or an area below :data:`MIN_AREA`.
    """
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
    area = poly_area(vs)
    if area < MIN_AREA:
        raise CrawlergripError(
            f"polygon area {area * 1e6:.3g} mm^2 is below {MIN_AREA * 1e6:g} mm^2 (almost no area)"
        )
