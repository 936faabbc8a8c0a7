"""The object YAML schema: `objects/<name>.yaml`.

Dimensions are in mm and grams at this boundary; `insertctl.units` converts them.
The object frame has its origin at the centre of the bottom face, z up along the object axis.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

# a size: Bullet's collision code has no meaning (and can crash) far outside hand-held scales
Pos = Annotated[float, Field(gt=0, le=1000)]
MIN_WIDTH_MM = 0.5  # thinnest outline, and shortest shaft, a simulated object may have
MIN_AREA_MM2 = 1.0


class _Shape(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Cylinder(_Shape):
    type: Literal["cylinder"] = Field(description="Shape kind.")
    diameter_mm: Pos = Field(description="Outer diameter.")


class Box(_Shape):
    type: Literal["box"] = Field(description="Shape kind.")
    width_mm: Pos = Field(description="Size along the object's x axis.")
    depth_mm: Pos = Field(description="Size along the object's y axis.")


class Prism(_Shape):
    type: Literal["prism"] = Field(description="Shape kind.")
    n_sides: int = Field(ge=3, le=64, description="Number of sides of the regular polygon.")
    across_flats_mm: Pos = Field(
        description="Distance between two opposite sides (or a side and the opposite vertex for odd n)."
    )


class Ellipse(_Shape):
    type: Literal["ellipse"] = Field(description="Shape kind.")
    major_mm: Pos = Field(description="Full length of the major axis (object x).")
    minor_mm: Pos = Field(description="Full length of the minor axis (object y).")


class Star(_Shape):
    type: Literal["star"] = Field(description="Shape kind.")
    n_points: int = Field(ge=3, le=16, description="Number of star points.")
    outer_diameter_mm: Pos = Field(description="Diameter through the tips.")
    inner_diameter_mm: Pos = Field(description="Diameter through the inner (reflex) corners.")

    @model_validator(mode="after")
    def _inner_smaller(self) -> Star:
        if self.inner_diameter_mm >= self.outer_diameter_mm:
            raise ValueError("inner_diameter_mm must be smaller than outer_diameter_mm")
        return self


class Flower(_Shape):
    type: Literal["flower"] = Field(description="Shape kind.")
    n_petals: int = Field(ge=3, le=12, description="Number of round petals.")
    outer_diameter_mm: Pos = Field(description="Diameter through the petal tips.")
    petal_depth_mm: Pos = Field(description="Radial depth of the notch between petals.")

    @model_validator(mode="after")
    def _depth_fits(self) -> Flower:
        if self.petal_depth_mm >= self.outer_diameter_mm / 2:
            raise ValueError("petal_depth_mm must be smaller than the outer radius")
        return self


class Polygon(_Shape):
    type: Literal["polygon"] = Field(description="Shape kind.")
    vertices_mm: list[tuple[float, float]] = Field(
        min_length=3, description="Outline vertices (x, y) about the object axis, in order."
    )


class Tube(_Shape):
    type: Literal["tube"] = Field(description="Shape kind.")
    outer_diameter_mm: Pos = Field(description="Outer diameter.")
    inner_diameter_mm: Pos = Field(description="Bore diameter.")

    @model_validator(mode="after")
    def _bore_smaller(self) -> Tube:
        if self.inner_diameter_mm >= self.outer_diameter_mm:
            raise ValueError("inner_diameter_mm must be smaller than outer_diameter_mm")
        return self


Shape = Annotated[
    Cylinder | Box | Prism | Ellipse | Star | Flower | Polygon | Tube,
    Field(discriminator="type"),
]


class Head(BaseModel):
    """A wider top part (the tactile paper's pegs carry one 8 mm wider than the shaft)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    wider_by_mm: Pos = Field(description="Head size minus shaft size (total, both sides).")
    height_mm: Pos = Field(description="Height of the head, on top of the shaft.")


class Groove(BaseModel):
    """A cross-shaped groove at the centre of every side face: tactile geometry only (what a
    vision-based tactile sensor images), the collision shape stays plain."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    width_mm: Pos = Field(description="Width of each bar of the cross.")
    depth_mm: Pos = Field(description="How deep the groove is cut into the face.")


class ObjectSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    name: str = Field(description="Registry name; equals the file stem.")
    paper: Literal["compliant-hand", "tactile", "collaborative", "user"] = Field(
        description="Which paper the object comes from."
    )
    role: str = Field(default="", description="Role in the paper, e.g. 'train', 'test'.")
    shape: Shape = Field(description="Cross-section; `type` picks the kind and its dimensions.")
    height_mm: Pos = Field(ge=MIN_WIDTH_MM, description="Shaft height (without the head).")
    mass_g: float = Field(gt=0, le=20000, description="Total mass.")
    friction: float = Field(
        gt=0, le=2.0, description="Friction coefficient of the object-hole pair."
    )
    clearance_mm: float = Field(
        gt=0, le=20, description="Default total clearance: hole size minus object size."
    )
    other_clearances_mm: list[Annotated[float, Field(gt=0, le=20)]] = Field(
        default_factory=list, description="Further clearances the paper tests with this object."
    )
    head: Head | None = Field(default=None, description="Optional wider top part.")
    groove: Groove | None = Field(
        default=None, description="Optional cross groove on the side faces (tactile only)."
    )
    simulated_clearance_mm: float | None = Field(
        default=None,
        gt=0,
        description="Set where simulation cannot hold the paper's clearance; `notes` says why.",
    )
    notes: str = Field(default="", description="Where dimensions come from and which were chosen.")

    @model_validator(mode="after")
    def _outline_is_a_plain_polygon(self) -> ObjectSpec:
        from insertctl.objects.geometry import outline  # geometry imports this module back

        try:
            poly = outline(self.shape)
        except ValueError as exc:
            raise ValueError(f"shape: {exc}") from None
        if poly.is_empty or not poly.area > 0:
            raise ValueError("shape: the outline encloses no area")
        area_mm2 = poly.area * 1e6
        rect = poly.minimum_rotated_rectangle.exterior.coords
        sides = [math.dist(rect[i], rect[i + 1]) * 1e3 for i in range(2)]
        if area_mm2 < MIN_AREA_MM2 or min(sides) < MIN_WIDTH_MM:
            raise ValueError(
                f"shape: the outline is {min(sides):.3g} mm thin with {area_mm2:.3g} mm² of area; "
                f"a simulated object needs at least {MIN_WIDTH_MM} mm and {MIN_AREA_MM2} mm²"
            )
        if max(sides) > 1000:
            raise ValueError(f"shape: the outline spans {max(sides):.4g} mm; at most 1000 mm")
        return self

    @property
    def sim_clearance_mm(self) -> float:
        return self.simulated_clearance_mm or self.clearance_mm
