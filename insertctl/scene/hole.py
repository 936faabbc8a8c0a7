"""The hole board: the object's outline grown by half the clearance per side, cut through a
square board (top face at z = 0 in the hole frame).

Three constructions (recipe `scene.hole.construction`):

- `trimesh` (default): one static concave triangle mesh. A peg resting across the rim touches
  one body (one contact manifold of at most 4 points). Its collision margin is BOARD_MARGIN_M
  (0.01 mm), about the depth at which Bullet contacts come to rest, so margin and resting
  penetration cancel and the mesh is built at nominal size.
- `convex_pieces`: static convex pieces, a thin ring around the hole (so each piece near the
  peg is small) and the rest of the board, from a constrained Delaunay triangulation merged
  into convex parts; each piece shrunk by its margin. A peg across the rim touches a dozen
  pieces with up to 4 points each: `make bench` measures the cost (`board_construction`).

- `box_ring` (round holes only): a ring of `ring_boxes` Bullet box primitives whose inner faces
  are tangent to the hole circle (in compound bodies of 16, Bullet's limit), inside a trimesh
  board with a wider hole. A tilted peg wedges on the boxes' flat faces and edges as a real one
  does on a rim; on the smooth trimesh wall a 5° peg slides in (tests/test_impedance.py).

tests/test_objects.py measures the clearance felt with the first two.
"""

from __future__ import annotations

from dataclasses import dataclass

import shapely
from shapely.geometry import Polygon, box

from insertctl.objects import geometry
from insertctl.scene.shapes import MESH_MARGIN_M, Part, create_shape

BOARD_MARGIN_M = 1e-5
RING_WIDTH_M = 0.004
RING_BOXES = 96
RING_BODY_BOXES = 16  # boxes per compound body


@dataclass(frozen=True)
class HoleGeometry:
    outline: Polygon  # the nominal hole opening, metres
    clearance: float
    board_size: float
    thickness: float
    vertices: tuple[tuple[float, float, float], ...]  # trimesh (also the visual shape)
    indices: tuple[int, ...]
    pieces: tuple[Part, ...] = ()  # convex_pieces construction
    ring_radius: float = 0.0  # box_ring construction: the hole circle the boxes touch
    ring_boxes: int = RING_BOXES  # box_ring construction: boxes around the circle

    @classmethod
    def for_shape(
        cls,
        shape,
        clearance: float,
        board_size: float,
        thickness: float,
        construction: str = "trimesh",
        ring_boxes: int = RING_BOXES,
    ) -> HoleGeometry:
        if construction == "box_ring":
            if shape.type != "cylinder":
                raise ValueError("the box_ring board holds round holes only")
            radius = shape.diameter_mm * 5e-4 + clearance / 2
            outer = geometry.outline(
                type(shape)(type="cylinder", diameter_mm=2e3 * (radius + RING_WIDTH_M))
            )
            board = cls.around(outer, 0.0, board_size, thickness)
            return cls(
                board.outline,
                clearance,
                board_size,
                thickness,
                board.vertices,
                board.indices,
                (),
                radius,
                ring_boxes,
            )
        segments = geometry.CURVE_SEGMENTS
        if geometry.is_curved(shape):
            segments = geometry.hole_segments(geometry.max_radius(shape) + clearance / 2, clearance)
        return cls.around(
            geometry.outline(shape, segments), clearance, board_size, thickness, construction
        )

    @classmethod
    def around(
        cls,
        object_outline: Polygon,
        clearance: float,
        board_size: float,
        thickness: float,
        construction: str = "trimesh",
    ) -> HoleGeometry:
        hole = geometry.grow(object_outline, clearance / 2)
        half = board_size / 2
        minx, miny, maxx, maxy = hole.bounds
        if max(abs(minx), abs(miny), maxx, maxy) >= half - 0.005:
            raise ValueError("board is too small for the hole (needs 5 mm of rim)")
        verts, idx = _board_mesh(hole, half, thickness)
        pieces = _convex_pieces(hole, half, thickness) if construction == "convex_pieces" else ()
        return cls(hole, clearance, board_size, thickness, verts, idx, pieces)


def _convex_pieces(hole: Polygon, half: float, thickness: float) -> tuple[Part, ...]:
    # The ring keeps pieces near the hole small: one decomposition of the whole board gives
    # fans whose bounding boxes all cover the hole, and the broadphase then pairs them all.
    ring = geometry.grow(hole, RING_WIDTH_M)
    regions = [ring.difference(hole), box(-half, -half, half, half).difference(ring)]
    pieces = [p for r in regions for p in geometry.convex_pieces_cached(r)]
    # slivers thinner than twice the margin vanish when shrunk; the margin covers them
    return tuple(
        Part("mesh", -thickness, 0.0, polygon=p)
        for p in pieces
        if not geometry.grow(p, -MESH_MARGIN_M).is_empty
    )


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


def create_board(
    client, hole: HoleGeometry, friction: float = 1.0, depth: float | None = None
) -> list[int]:
    """The board's static bodies; with `depth` (m), a plug closes the hole that deep."""
    # the triangle mesh is also the visual shape, so `insertctl show --record` draws the board
    verts, idx = [list(v) for v in hole.vertices], list(hole.indices)
    visual = client.createVisualShape(
        client.GEOM_MESH, vertices=verts, indices=idx, rgbaColor=[0.72, 0.55, 0.36, 1]
    )
    if hole.ring_radius:
        bodies = _box_ring(client, hole) + _mesh_board(client, hole, verts, idx, visual)
        margin = BOARD_MARGIN_M
    elif hole.pieces:
        bodies = [
            client.createMultiBody(baseMass=0, baseCollisionShapeIndex=create_shape(client, p))
            for p in hole.pieces
        ]
        margin = MESH_MARGIN_M
        bodies.append(
            client.createMultiBody(
                baseMass=0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=visual
            )
        )
    else:
        bodies = _mesh_board(client, hole, verts, idx, visual)
        margin = BOARD_MARGIN_M
    if depth is not None:
        bodies.append(_plug(client, hole, depth))
    for body in bodies:
        client.changeDynamics(
            body, -1, collisionMargin=margin, lateralFriction=friction, restitution=0.0
        )
    return bodies


def _plug(client, hole: HoleGeometry, depth: float) -> int:
    """A box filling the hole from `depth` down to the board's underside (overlapping the
    board's solid around it, which static bodies may)."""
    x0, y0, x1, y1 = hole.outline.bounds
    half = [(x1 - x0) / 2 + 0.005, (y1 - y0) / 2 + 0.005, (hole.thickness - depth) / 2]
    shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=half)
    center = [(x0 + x1) / 2, (y0 + y1) / 2, -depth - half[2]]
    return client.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape, basePosition=center)


def _mesh_board(client, hole: HoleGeometry, verts, idx, visual) -> list[int]:
    shape = client.createCollisionShape(
        client.GEOM_MESH, vertices=verts, indices=idx, flags=client.GEOM_FORCE_CONCAVE_TRIMESH
    )
    return [
        client.createMultiBody(
            baseMass=0, baseCollisionShapeIndex=shape, baseVisualShapeIndex=visual
        )
    ]


def _box_ring(client, hole: HoleGeometry) -> list[int]:
    """`ring_boxes` boxes with inner faces tangent to the hole circle, full board height; each
    box's margin lies inside it (Bullet primitives), so the circle is felt at nominal size."""
    import math

    r, depth, t, n = hole.ring_radius, RING_WIDTH_M, hole.thickness, hole.ring_boxes
    half_tangent = (r + depth) * math.tan(math.pi / n) * 1.02  # no gaps at the corners
    bodies = []
    for first in range(0, n, RING_BODY_BOXES):
        last = min(first + RING_BODY_BOXES, n)
        angles = [2 * math.pi * k / n for k in range(first, last)]
        shape = client.createCollisionShapeArray(
            [client.GEOM_BOX] * len(angles),
            halfExtents=[[depth / 2, half_tangent, t / 2]] * len(angles),
            collisionFramePositions=[
                [(r + depth / 2) * math.cos(a), (r + depth / 2) * math.sin(a), -t / 2]
                for a in angles
            ],
            collisionFrameOrientations=[client.getQuaternionFromEuler([0, 0, a]) for a in angles],
        )
        bodies.append(client.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape))
    return bodies
