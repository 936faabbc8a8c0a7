"""A vision-based tactile sensor like the GelSight Mini (tactile paper, Sec. III-B): an
elastic gel pad on a finger, imaged from behind by a camera under three coloured lights.

An image is made from the simulated contact, never from a label:

1. **Depth.** The object's face seen by the pad, at the pose of the face relative to the pad
   that the physics reports (in-plane offset u, v and rotation θ about the pad's normal), is
   rastered analytically: the face's rectangle minus its cross groove. Edges are
   anti-aliased by pixel coverage from signed distances. The gel is pressed in by an
   indentation set from the pad's normal force (as TACTO does: Bullet's rigid overlap is not a
   gel indentation), clipped to the gel's thickness; a groove deeper than the indentation
   leaves the gel untouched there.
2. **Gel.** The deformation is smoothed (the gel spreads a contact) with the contact itself
   restored, so pressed regions keep their edges.
3. **Shading.** Surface normals of the deformed gel, three coloured lights (red, green, blue
   from three azimuths), Lambertian, added to a static background image of the unpressed
   sensor; Gaussian noise; uint8.

No contact gives the background image exactly (plus noise). A measured prototype found this
analytic raster within 1–2 % of the contact pixels of pybullet's camera behind the pad, at a
fraction of its cost (../PHYSICS_NOTES.md: tactile section).

Frames: the pad frame has its origin at the pad's centre, u along the image's columns (x, the
pad's 18.6 mm side), v along its rows (y, 14.3 mm), the normal out of the gel towards the
object. The face frame has its origin at the face's centre, with the groove's bars along its
axes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class GelSightParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    pad_width_mm: float = Field(18.6, gt=0, le=100, description="Pad size along the image's x.")
    pad_height_mm: float = Field(14.3, gt=0, le=100, description="Pad size along the image's y.")
    width_px: int = Field(320, ge=8, le=2048, description="Image columns.")
    height_px: int = Field(240, ge=8, le=2048, description="Image rows.")
    gel_thickness_mm: float = Field(
        2.0, gt=0, le=10, description="Deformation is clipped to this (the gel's thickness)."
    )
    indent_mm_per_n: float = Field(
        0.05, gt=0, description="Indentation per newton of normal force (TACTO: 5 mm at 100 N)."
    )
    max_indent_mm: float = Field(1.5, gt=0, description="Largest indentation.")
    blur_mm: float = Field(0.25, ge=0, description="Std. dev. of the gel's spread of a contact.")
    light_elevation_deg: float = Field(
        30.0, gt=0, lt=90, description="Elevation of the three lights above the pad's plane."
    )
    shading_gain: float = Field(
        400.0, ge=0, description="Intensity (0–255 scale) per unit of Lambertian change."
    )
    noise_std: float = Field(2.0, ge=0, description="Gaussian noise on each channel (0–255).")
    background_seed: int = Field(0, ge=0, description="Seed of the static background image.")


@dataclass(frozen=True)
class Face:
    """A flat face of width × height (mm) with a cross groove of `groove_width` (mm) cut
    `groove_depth` (mm) deep through its centre (no groove when the width is 0)."""

    width: float
    height: float
    groove_width: float = 0.0
    groove_depth: float = 0.0

    @classmethod
    def of(cls, spec) -> Face:
        """A side face of a box peg (`insertctl.objects.spec.ObjectSpec`), across its shaft."""
        if spec.shape.type != "box":
            raise ValueError(f"{spec.name}: tactile faces are modelled for box pegs only")
        groove = spec.groove
        return cls(
            spec.shape.width_mm,
            spec.height_mm,
            groove.width_mm if groove else 0.0,
            groove.depth_mm if groove else 0.0,
        )


def _coverage(signed_distance: np.ndarray, pixel: float) -> np.ndarray:
    """Fraction of a pixel inside a shape, from the signed distance (negative inside) of its
    centre: a linear ramp one pixel wide, the anti-aliased edge."""
    return np.clip(0.5 - signed_distance / pixel, 0.0, 1.0)


class GelSight:
    """One sensor; `depth` and `image` are pure functions of the contact."""

    def __init__(self, params: GelSightParams | None = None) -> None:
        p = self.p = params or GelSightParams()
        self.pixel_mm = p.pad_width_mm / p.width_px  # along u (columns)
        self.row_mm = p.pad_height_mm / p.height_px  # along v (rows)
        u = (np.arange(p.width_px) + 0.5) * self.pixel_mm - p.pad_width_mm / 2
        v = (np.arange(p.height_px) + 0.5) * self.row_mm - p.pad_height_mm / 2
        # pixel centres, mm, (rows, cols); float32 like the image pipeline
        self.u, self.v = (a.astype(np.float32) for a in np.meshgrid(u, v))
        el = math.radians(p.light_elevation_deg)
        self.lights = np.array(
            [[math.cos(el) * math.cos(a), math.cos(el) * math.sin(a), math.sin(el)]
             for a in np.radians([90.0, 210.0, 330.0])]
        )  # fmt: skip
        self.background = self._background()
        self._background_f32 = self.background.astype(np.float32)

    def indentation(self, normal_force_n: float) -> float:
        p = self.p
        return min(p.max_indent_mm, max(0.0, normal_force_n) * p.indent_mm_per_n)

    def depth(self, face: Face, u_mm: float, v_mm: float, theta_rad: float, indent_mm: float):
        """The gel's deformation (mm, rows × cols) under `face` whose centre sits at (u, v) in
        the pad frame, turned by θ about the pad's normal, pressed `indent_mm` in."""
        c, s = math.cos(theta_rad), math.sin(theta_rad)
        du, dv = self.u - u_mm, self.v - v_mm
        x, y = c * du + s * dv, -s * du + c * dv  # pixel centres in the face frame
        px = 0.5 * (self.pixel_mm + self.row_mm)
        ax, ay = np.abs(x), np.abs(y)
        outside = np.maximum(ax - face.width / 2, ay - face.height / 2)
        on_face = _coverage(outside, px)
        if face.groove_width > 0:
            half = face.groove_width / 2
            in_groove = _coverage(np.minimum(ax, ay) - half, px)
        else:
            in_groove = 0.0
        press = min(indent_mm, self.p.gel_thickness_mm)
        groove_press = max(0.0, press - face.groove_depth)
        return on_face * (press - in_groove * (press - groove_press))

    def image(self, deformation: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """The sensor's RGB image (rows × cols × 3, uint8) of a deformation map. Computed in
        float32 with the three lights fused per channel: no (rows × cols × 3) temporaries
        beyond the image itself."""
        from scipy.ndimage import gaussian_filter

        p = self.p
        shaded = self._background_f32.copy()
        if deformation.any():
            deformation = deformation.astype(np.float32, copy=False)
            sigma = (p.blur_mm / self.row_mm, p.blur_mm / self.pixel_mm)
            smooth = gaussian_filter(deformation, sigma, mode="nearest", truncate=3.0)
            contact = deformation > 0.5 * deformation.max()
            smooth[contact] = np.maximum(smooth[contact], deformation[contact])
            gy, gx = np.gradient(smooth, self.row_mm, self.pixel_mm)
            inv = 1.0 / np.sqrt(gx * gx + gy * gy + 1.0)
            # Lambertian change against the flat gel, per light: n·l − l_z with the gel's
            # normal n = (−gx, −gy, 1) / |·|; zero where the gel is not deformed
            for k, (lx, ly, lz) in enumerate(self.lights.astype(np.float32)):
                change = (lz - lx * gx - ly * gy) * inv - lz
                shaded[..., k] += np.float32(p.shading_gain) * change
        if rng is not None and p.noise_std > 0:
            noise = rng.standard_normal(shaded.shape, dtype=np.float32)
            shaded += np.float32(p.noise_std) * noise
        np.rint(shaded, out=shaded)
        return np.clip(shaded, 0, 255, out=shaded).astype(np.uint8)

    def _background(self) -> np.ndarray:
        """The unpressed sensor: a soft colour gradient from the lights and a vignette, with a
        fixed fine texture (seeded)."""
        p = self.p
        rng = np.random.default_rng(p.background_seed)
        r = np.hypot(self.u / (p.pad_width_mm / 2), self.v / (p.pad_height_mm / 2))
        vignette = 1.0 - 0.25 * r**2
        base = np.empty((p.height_px, p.width_px, 3))
        for k, light in enumerate(self.lights):
            toward = (self.u * light[0] + self.v * light[1]) / p.pad_width_mm
            base[..., k] = (120.0 + 40.0 * toward) * vignette
        base += rng.normal(0.0, 1.5, base.shape)
        return np.clip(np.rint(base), 0, 255).astype(np.uint8)


def pad_images(sensor: GelSight, face: Face, views, rng: np.random.Generator | None) -> list:
    """Each pad's image of the face from its view (`insertctl.scene.gripper.PadView`): the
    offset, rotation and normal force the physics reported after a grasp."""
    return [
        sensor.image(
            sensor.depth(face, v.u_mm, v.v_mm, v.theta_rad, sensor.indentation(v.normal_force_n)),
            rng,
        )
        for v in views
    ]


def downsample(image: np.ndarray, k: int) -> np.ndarray:
    """Mean over k × k pixel blocks, rounded half to even (uint8 in, uint8 out). In integers:
    the block sums (exact, as in float32, which holds them exactly) by strided adds of rows,
    then of columns, divided by k² with numpy's `rint` rounding."""
    if k == 1:
        return image
    h, w, ch = image.shape
    rows = image[0::k].astype(np.uint16)
    for i in range(1, k):
        rows += image[i::k]
    sums = rows[:, 0::k].copy()
    for j in range(1, k):
        sums += rows[:, j::k]
    q, r = np.divmod(sums, k * k)
    twice = 2 * r  # against k²: over half rounds up, an exact half to the even neighbour
    q += (twice > k * k) | ((twice == k * k) & (q % 2 == 1))
    return q.astype(np.uint8)


def decode_images(rows) -> np.ndarray:
    """(N, 2, h, w, 3) uint8 from a pairs table's image columns."""
    h, w = int(rows["image_h"].iloc[0]), int(rows["image_w"].iloc[0])
    flat = np.frombuffer(b"".join(rows["images"]), dtype=np.uint8)
    return flat.reshape(len(rows), 2, h, w, 3)
