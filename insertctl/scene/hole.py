"""The hole board: the object's outline grown by half the clearance per side, cut through a
square board (top face at z = 0 in the hole frame).

The board is one static concave triangle mesh. Measured against a board of convex pieces:
a peg resting across the rim touches one mesh body (one contact manifold of at most 4
points) instead of a dozen pieces with 4 points each, which made stepping 3-4x slower; and
a triangle mesh needs no convex decomposition for star or flower holes. Its collision margin
is BOARD_MARGIN_M (0.01 mm), about the depth at which Bullet contacts come to rest under the
probe's push, so margin and resting penetration cancel and the mesh is built at nominal size
(tests/test_objects.py measures the clearance felt).
"""

from __future__ import annotations

from dataclasses import dataclass

import shapely
from shapely.geometry import Polygon, box

from insertctl.objects import geometry

BOARD_MARGIN_M = 1e-5


@dataclass(frozen=True)
class HoleGeometry:
    outline: Polygon  # the nominal hole opening, metres
    clearance: float
    board_size: float
    thickness: float
    vertices: tuple[tuple[float, float, float], ...]
    indices: tuple[int, ...]

    @classmethod
    def for_shape(cls, shape, clearance: float, board_size: float, thickness: float) -> HoleGeometry:
        segments = geometry.CURVE_SEGMENTS
        if geometry.is_curved(shape):
            segments = geometry.hole_segments(geometry.max_radius(shape) + clearance / 2, clearance)
        return cls.around(geometry.outline(shape, segments), clearance, board_size, thickness)

    @classmethod
    def around(cls, object_outline: Polygon, clearance: float, board_size: float, thickness: float) -> HoleGeometry:
        hole = geometry.grow(object_outline, clearance / 2)
        half = board_size / 2
        minx, miny, maxx, maxy = hole.bounds
        if max(abs(minx), abs(miny), maxx, maxy) >= half - 0.005:
            raise ValueError("board is too small for the hole (needs 5 mm of rim)")
        verts, idx = _board_mesh(hole, half, thickness)
        return cls(hole, clearance, board_size, thickness, verts, idx)


def _board_mesh(hole: Polygon, half: float, thickness: float):
    """Closed triangle mesh of the square slab minus the hole: top, bottom, hole walls, sides."""
    outer = box(-half, -half, half, half)
    top_z, bottom_z = 0.0, -thickness
    verts: list[tuple[float, float, float]] = []
    idx: list[int] = []

    def add(x: float, y: float, z: float) -> int:
        verts.append((float(x), float(y), float(z)))
        return len(verts) - 1

    for tri in shapely.constrained_delaunay_triangles(outer.difference(hole)).geoms:
        tri = shapely.geometry.polygon.orient(tri, 1.0)  # counter-clockwise seen from above
        (x0, y0), (x1, y1), (x2, y2) = list(tri.exterior.coords)[:3]
        idx += [add(x0, y0, top_z), add(x1, y1, top_z), add(x2, y2, top_z)]
        idx += [add(x0, y0, bottom_z), add(x2, y2, bottom_z), add(x1, y1, bottom_z)]
    for ring in (hole.exterior, outer.exterior):
        pts = list(ring.coords)
        for (xa, ya), (xb, yb) in zip(pts[:-1], pts[1:], strict=True):
            a, b = add(xa, ya, top_z), add(xb, yb, top_z)
            c, d = add(xb, yb, bottom_z), add(xa, ya, bottom_z)
            idx += [a, b, c, a, c, d]
    return tuple(verts), tuple(idx)


def create_board(client, hole: HoleGeometry, friction: float = 1.0) -> list[int]:
    shape = client.createCollisionShape(
        client.GEOM_MESH, vertices=[list(v) for v in hole.vertices], indices=list(hole.indices), flags=client.GEOM_FORCE_CONCAVE_TRIMESH
    )
    # a visual twin, so the CPU renderer (`insertctl show --record`) draws the board
    visual = client.createVisualShape(client.GEOM_MESH, vertices=[list(v) for v in hole.vertices], indices=list(hole.indices), rgbaColor=[0.72, 0.55, 0.36, 1])
    body = client.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape, baseVisualShapeIndex=visual)
    client.changeDynamics(body, -1, collisionMargin=BOARD_MARGIN_M, lateralFriction=friction, restitution=0.0)
    return [body]
