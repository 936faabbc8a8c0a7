"""Bullet collision shapes from outlines, with the collision margin accounted for.

Box and cylinder primitives keep their margin inside their dimensions. Convex meshes carry
it outside (about 1 mm by default), so each mesh piece is shrunk by MESH_MARGIN_M and the
margin set to that value: the surface felt in simulation is the nominal one.
"""

from __future__ import annotations

from dataclasses import dataclass

from shapely.geometry import Polygon

from insertctl.objects.geometry import grow

MESH_MARGIN_M = 1e-4


@dataclass(frozen=True)
class Part:
    """One convex piece of a body: a primitive or an extruded convex polygon, z0 < z1."""

    kind: str  # "box", "cylinder" or "mesh"
    z0: float
    z1: float
    center: tuple[float, float] = (0.0, 0.0)
    half_xy: tuple[float, float] = (0.0, 0.0)  # box
    radius: float = 0.0  # cylinder
    polygon: Polygon | None = None  # mesh

    @property
    def volume(self) -> float:
        h = self.z1 - self.z0
        if self.kind == "box":
            return 4 * self.half_xy[0] * self.half_xy[1] * h
        if self.kind == "cylinder":
            return 3.141592653589793 * self.radius**2 * h
        return self.polygon.area * h

    @property
    def frame(self) -> tuple[float, float, float]:
        """Where the shape's own origin sits in the body frame."""
        if self.kind == "mesh":
            return (0.0, 0.0, 0.0)
        return (self.center[0], self.center[1], (self.z0 + self.z1) / 2)


def mesh_vertices(part: Part) -> list[tuple[float, float, float]]:
    """Corner points of a mesh part, shrunk by MESH_MARGIN_M on every face."""
    core = grow(part.polygon, -MESH_MARGIN_M)
    z0, z1 = part.z0 + MESH_MARGIN_M, part.z1 - MESH_MARGIN_M
    return [(x, y, z) for x, y in list(core.exterior.coords)[:-1] for z in (z0, z1)]


def create_shape(client, part: Part) -> int:
    """A convex mesh collision shape for a static piece (set its body's margin to MESH_MARGIN_M)."""
    return client.createCollisionShape(
        client.GEOM_MESH, vertices=[list(v) for v in mesh_vertices(part)]
    )
