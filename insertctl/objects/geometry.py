"""Cross-section outlines (shapely, metres) and their convex decomposition.

The hole is the object's outline grown by half the clearance on every side; the board is a
rectangle minus that hole, cut into convex pieces so each can be a Bullet convex shape.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import shapely
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry.base import BaseGeometry

from insertctl.objects import spec as S
from insertctl.units import mm_to_m

# Segments of curved outlines. Holes use as few as keep the polygon's corners within
# HOLE_CORNER_TOL of the clearance (see `hole_segments`): fewer triangles near the peg.
CURVE_SEGMENTS = 64
HOLE_CORNER_TOL = 0.1
MIN_SEGMENTS, MAX_SEGMENTS = 32, 192


def hole_segments(radius: float, clearance: float) -> int:
    """Fewest sides n (a multiple of 4) whose extra travel towards a corner,
    2 r (sec(pi/n) - 1), stays within HOLE_CORNER_TOL * clearance."""
    n = MIN_SEGMENTS
    while (
        n < MAX_SEGMENTS
        and 2 * radius * (1 / math.cos(math.pi / n) - 1) > HOLE_CORNER_TOL * clearance
    ):
        n += 4
    return n


def regular_polygon(n: int, circumradius: float, phase: float = 0.0) -> list[tuple[float, float]]:
    return [
        (
            circumradius * math.cos(phase + 2 * math.pi * k / n),
            circumradius * math.sin(phase + 2 * math.pi * k / n),
        )
        for k in range(n)
    ]


def _circle(radius: float, n: int) -> list[tuple[float, float]]:
    # Inscribed radius = radius; a flat side faces +x, so travel along x meets sides, not corners.
    return regular_polygon(n, radius / math.cos(math.pi / n), math.pi / n)


def outline(shape: S.Shape, segments: int = CURVE_SEGMENTS) -> ShapelyPolygon:
    """The outer cross-section of a shape, in metres, centred on the object axis.
    Curves (circles, ellipses) are polygons of `segments` sides."""
    if isinstance(shape, S.Cylinder):
        pts = _circle(mm_to_m(shape.diameter_mm) / 2, segments)
    elif isinstance(shape, S.Tube):
        pts = _circle(mm_to_m(shape.outer_diameter_mm) / 2, segments)
    elif isinstance(shape, S.Box):
        w, d = mm_to_m(shape.width_mm) / 2, mm_to_m(shape.depth_mm) / 2
        pts = [(w, d), (-w, d), (-w, -d), (w, -d)]
    elif isinstance(shape, S.Prism):
        n = shape.n_sides
        flats = mm_to_m(shape.across_flats_mm)
        apothem = flats / 2 if n % 2 == 0 else flats / (1 + 1 / math.cos(math.pi / n))
        pts = regular_polygon(n, apothem / math.cos(math.pi / n), math.pi / n)
    elif isinstance(shape, S.Ellipse):
        a, b = mm_to_m(shape.major_mm) / 2, mm_to_m(shape.minor_mm) / 2
        t = np.linspace(0, 2 * math.pi, segments, endpoint=False)
        pts = list(zip(a * np.cos(t), b * np.sin(t), strict=True))
    elif isinstance(shape, S.Star):
        ro, ri = mm_to_m(shape.outer_diameter_mm) / 2, mm_to_m(shape.inner_diameter_mm) / 2
        n = shape.n_points
        pts = [
            (
                (ro if k % 2 == 0 else ri) * math.cos(math.pi * k / n),
                (ro if k % 2 == 0 else ri) * math.sin(math.pi * k / n),
            )
            for k in range(2 * n)
        ]
    elif isinstance(shape, S.Flower):
        ro = mm_to_m(shape.outer_diameter_mm) / 2
        depth = mm_to_m(shape.petal_depth_mm)
        n = shape.n_petals
        t = np.linspace(0, 2 * math.pi, n * 12, endpoint=False)
        r = ro - depth * (1 - np.abs(np.cos(n * t / 2))) ** 1.5
        pts = list(zip(r * np.cos(t), r * np.sin(t), strict=True))
    elif isinstance(shape, S.Polygon):
        pts = [(mm_to_m(x), mm_to_m(y)) for x, y in shape.vertices_mm]
    else:  # pragma: no cover - the discriminated union admits nothing else
        raise TypeError(shape)
    poly = ShapelyPolygon(pts)
    if not poly.is_valid:
        raise ValueError("the outline intersects itself (or repeats a vertex)")
    return shapely.geometry.polygon.orient(poly, 1.0)


def max_radius(shape: S.Shape) -> float:
    b = outline(shape).bounds
    return max(abs(v) for v in b)


def is_curved(shape: S.Shape) -> bool:
    return isinstance(shape, (S.Cylinder, S.Tube, S.Ellipse))


def grow(poly: BaseGeometry, distance: float) -> ShapelyPolygon:
    """Offset an outline by `distance` (negative shrinks), mitred so straight sides stay straight."""
    return poly.buffer(distance, join_style="mitre", mitre_limit=10.0)


def is_convex(poly: BaseGeometry, rel_tol: float = 1e-9) -> bool:
    return poly.convex_hull.area - poly.area <= rel_tol * max(poly.area, 1e-12)


def convex_pieces(region: BaseGeometry) -> list[ShapelyPolygon]:
    """Cut a polygon (holes allowed) into convex pieces.

    Constrained Delaunay triangles, then greedy merging of neighbours while the union stays
    convex (Hertel–Mehlhorn style): few pieces, none crossing the hole's reflex corners.
    """
    if is_convex(region) and not getattr(region, "interiors", []):
        return [region]
    tris = list(shapely.constrained_delaunay_triangles(region).geoms)
    pieces = [shapely.normalize(t) for t in tris]
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                a, b = pieces[i], pieces[j]
                if a.intersection(b).length <= 1e-12:
                    continue
                union = a.union(b)
                if union.geom_type == "Polygon" and is_convex(union, 1e-7):
                    pieces[i] = shapely.normalize(union.simplify(0))
                    pieces.pop(j)
                    merged = True
                    break
            if merged:
                break
    return pieces


@lru_cache(maxsize=64)
def _cached_pieces(wkb: bytes) -> tuple[ShapelyPolygon, ...]:
    return tuple(convex_pieces(shapely.from_wkb(wkb)))


def convex_pieces_cached(region: BaseGeometry) -> list[ShapelyPolygon]:
    return list(_cached_pieces(shapely.to_wkb(region)))
