"""A controller maps a glance to a planar action a = (dx_m, dy_m, dyaw_rad) in the hole frame."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from insertctl.glance.base import Glance


class Controller(Protocol):
    def act(self, glance: Glance, rng: np.random.Generator) -> np.ndarray: ...


def clip_planar(action: np.ndarray, max_step_m: float) -> np.ndarray:
    norm = float(np.hypot(action[0], action[1]))
    if norm > max_step_m:
        action = action.copy()
        action[:2] *= max_step_m / norm
    return action
