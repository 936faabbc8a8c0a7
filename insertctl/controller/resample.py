"""Data collection by resampling (compliant-hand paper IV-B): every glance at a fresh error.

It reads the glance's ground truth to move the object to its next drawn error, so it drives
the collect stage only. Insertion does not end its episodes: after a glance inside the hole
the next move lifts the object out to the next draw.
"""

from __future__ import annotations

import math

import numpy as np

from insertctl.controller.base import Controller
from insertctl.controller.params import ResampleParams
from insertctl.glance.base import Glance
from insertctl.units import deg_to_rad, mm_to_m


class ResampleController(Controller):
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
        self.target = rng.uniform(-1.0, 1.0, size=3) * half
        return self.target - np.asarray(glance.error)

    def aim(self, scene) -> np.ndarray:
        """The move to the drawn error, from where the object hangs once lifted (it shifts in
        a compliant grasp between the press and the lift). The wrist turns about its own
        axis and the object's bottom sits off it by d (in the palm frame, tilt included), so
        the move is (target - R(yaw') d) - (now - R(yaw) d)."""
        target = self.target
        x, y, _, _, _, obj_yaw = scene.error()
        pos, yaw = scene.flange()
        turn = target[2] - obj_yaw
        # the object's bottom relative to the flange axis, in the world, now
        d = np.array([x - pos[0], y - pos[1]])
        c, s = math.cos(turn), math.sin(turn)
        after = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
        move = (target[:2] - after) - (np.array([x, y]) - d)
        return np.array([move[0], move[1], turn])
