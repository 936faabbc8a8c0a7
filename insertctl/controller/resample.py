"""Data collection by resampling (compliant-hand paper IV-B): every glance at a fresh error.

It reads the glance's ground truth to move the object to its next drawn error, so it drives
the collect stage only. Insertion does not end its episodes: after a glance inside the hole
the next move lifts the object out to the next draw.
"""

from __future__ import annotations

import numpy as np

from insertctl.controller.params import ResampleParams
from insertctl.glance.base import Glance
from insertctl.units import deg_to_rad, mm_to_m


class ResampleController:
    continues_after_insertion = True

    def __init__(self, params: ResampleParams, models: dict | None = None) -> None:
        self.p = params

    def bind(self, recipe) -> None:
        u = recipe.uncertainty
        self.half = np.array([mm_to_m(u.x_range_mm), mm_to_m(u.y_range_mm), deg_to_rad(u.yaw_deg)])

    def describe(self) -> str:
        return f"fresh error per glance, {self.p.inside_fraction:.0%} inside the hole"

    def act(self, glance: Glance, rng: np.random.Generator) -> np.ndarray:
        p = self.p
        inside = rng.uniform() < p.inside_fraction
        half = (
            np.array([mm_to_m(p.inside_mm), mm_to_m(p.inside_mm), deg_to_rad(p.inside_deg)])
            if inside
            else self.half
        )
        target = rng.uniform(-1.0, 1.0, size=3) * half
        return target - np.asarray(glance.error)
