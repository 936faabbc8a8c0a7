"""Random actions: the compliant-hand paper's baseline for the complexity of the task (Table III)."""

from __future__ import annotations

import numpy as np

from insertctl.controller.base import Controller
from insertctl.controller.params import RandomParams
from insertctl.controller.sl import judge
from insertctl.glance.base import Glance
from insertctl.units import deg_to_rad, mm_to_m


class RandomController(Controller):
    def __init__(self, params: RandomParams, models: dict | None = None) -> None:
        self.step = mm_to_m(params.max_step_mm)
        self.yaw = deg_to_rad(params.max_yaw_step_deg)
        self.classifier = judge(params, models)  # the episode's judge, or None (ground truth)

    def describe(self) -> str:
        return f"dx, dy ~ U[-{self.step * 1e3:g}, {self.step * 1e3:g}] mm, dyaw ~ U[-{np.degrees(self.yaw):g}, {np.degrees(self.yaw):g}] deg"

    def act(self, glance: Glance, rng: np.random.Generator) -> np.ndarray:
        u = rng.uniform(-1.0, 1.0, size=3)
        return np.array([u[0] * self.step, u[1] * self.step, u[2] * self.yaw])
