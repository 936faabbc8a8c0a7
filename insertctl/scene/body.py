"""The grasped object as one Bullet body with a compound collision shape."""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

from insertctl.atomic import write_text
from insertctl.objects import geometry
from insertctl.objects import spec as S
from insertctl.scene.shapes import MESH_MARGIN_M, Part, mesh_vertices
from insertctl.units import g_to_kg, mm_to_m


def _section_parts(shape: S.Shape, poly, z0: float, z1: float, widen: float = 0.0) -> list[Part]:
    """Parts for one extruded section; `widen` grows the outline on every side (a head)."""
    if isinstance(shape, (S.Cylinder, S.Tube)):
        d = shape.diameter_mm if isinstance(shape, S.Cylinder) else shape.outer_diameter_mm
        return [Part("cylinder", z0, z1, radius=mm_to_m(d) / 2 + widen)]
    if isinstance(shape, S.Box):
        half = (mm_to_m(shape.width_mm) / 2 + widen, mm_to_m(shape.depth_mm) / 2 + widen)
        return [Part("box", z0, z1, half_xy=half)]
    section = geometry.grow(poly, widen) if widen else poly
    return [Part("mesh", z0, z1, polygon=p) for p in geometry.convex_pieces_cached(section)]


@dataclass(frozen=True)
class ObjectGeometry:
    """Everything about an object that does not depend on the Bullet world: built once."""

    spec: S.ObjectSpec
    outline: object  # shapely Polygon, metres
    parts: tuple[Part, ...]
    height: float  # total, head included
    mass: float

    @classmethod
    def from_spec(
        cls, spec: S.ObjectSpec, segments: int = geometry.CURVE_SEGMENTS
    ) -> ObjectGeometry:
        """`segments`: sides of the polygon standing for a curved outline (recipe
        `scene.curve_segments`; a round one is a Bullet cylinder, whatever it says)."""
        poly = geometry.outline(spec.shape, segments)
        h = mm_to_m(spec.height_mm)
        parts = _section_parts(spec.shape, poly, 0.0, h)
        total = h
        if spec.head is not None:
            hh = mm_to_m(spec.head.height_mm)
            parts += _section_parts(
                spec.shape, poly, h, h + hh, widen=mm_to_m(spec.head.wider_by_mm) / 2
            )
            total = h + hh
        return cls(spec, poly, tuple(parts), total, g_to_kg(spec.mass_g))


def create_object_body(client, geom: ObjectGeometry, position, orientation) -> int:
    """One rigid body whose frame is the object frame (bottom centre) and whose collision
    shape holds every part: primitives directly, convex pieces as OBJ hulls (mesh cache).

    A single base body (not fixed links) because collision margins can be set on a base
    shape and its compound children, not on the links of a multibody.
    """
    parts = geom.parts
    com = center_of_mass(parts)
    types, half, radii, lengths, files, frames = [], [], [], [], [], []
    for part in parts:
        types.append(
            {"box": client.GEOM_BOX, "cylinder": client.GEOM_CYLINDER, "mesh": client.GEOM_MESH}[
                part.kind
            ]
        )
        half.append([part.half_xy[0], part.half_xy[1], (part.z1 - part.z0) / 2])
        radii.append(part.radius)
        lengths.append(part.z1 - part.z0)
        files.append(str(piece_obj(part)) if part.kind == "mesh" else "")
        frames.append(list(part.frame))
    shape = client.createCollisionShapeArray(
        shapeTypes=types,
        halfExtents=half,
        radii=radii,
        lengths=lengths,
        fileNames=files,
        meshScales=[[1, 1, 1]] * len(parts),
        collisionFramePositions=frames,
    )
    body = client.createMultiBody(
        baseMass=geom.mass,
        baseCollisionShapeIndex=shape,
        basePosition=position,
        baseOrientation=orientation,
        baseInertialFramePosition=com,
    )
    margin = MESH_MARGIN_M if any(p.kind == "mesh" for p in parts) else None
    if margin is not None:
        client.changeDynamics(body, -1, collisionMargin=margin)
    client.changeDynamics(body, -1, lateralFriction=geom.spec.friction, restitution=0.0)
    return body


def mesh_cache_dir() -> Path:
    """pybullet builds compound shapes from mesh files only: pieces are cached by content, so
    every process and run shares them and nothing is left to clean up. Falls back to the
    temporary folder where the home cache is not writable."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    path = Path(base) / "insertctl" / "meshes"
    try:
        path.mkdir(parents=True, exist_ok=True)
        if os.access(path, os.W_OK):
            return path
    except OSError:
        pass
    import tempfile

    return Path(tempfile.gettempdir()) / "insertctl-meshes"


def piece_obj(part: Part) -> Path:
    """The margin-shrunk extruded piece as a closed OBJ prism (Bullet takes its convex hull,
    from the vertices that faces use)."""
    verts = mesh_vertices(part)  # (bottom, top) per outline corner
    n = len(verts) // 2
    lines = [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in verts]
    for k in range(n):
        a, b = 2 * k + 1, 2 * ((k + 1) % n) + 1  # OBJ counts from 1
        lines.append(f"f {a} {b} {b + 1} {a + 1}")
    lines.append("f " + " ".join(str(2 * k + 1) for k in reversed(range(n))))
    lines.append("f " + " ".join(str(2 * k + 2) for k in range(n)))
    text = "\n".join(lines) + "\n"
    path = mesh_cache_dir() / f"{hashlib.sha256(text.encode()).hexdigest()[:20]}.obj"
    if not path.exists():
        write_text(path, text)
    return path


def center_of_mass(parts) -> list[float]:
    """Volume-weighted centroid of the parts (uniform density), object frame."""
    vol = sum(p.volume for p in parts)
    return [
        sum(c[i] * p.volume for c, p in zip(map(_com, parts), parts, strict=True)) / vol
        for i in range(3)
    ]


def _com(part: Part) -> list[float]:
    if part.kind == "mesh":
        c = part.polygon.centroid
        return [c.x, c.y, (part.z0 + part.z1) / 2]
    return list(part.frame)
