"""Direct Force Control, compliant-hand paper III-E.

While pushing down, the object tilts towards the hole and the wrist feels a planar reaction;
moving against the measured force drives the object towards the hole.
"""

from __future__ import annotations

import math

import numpy as np

from insertctl.controller.base import Controller, clip_planar
from insertctl.controller.params import DFCParams
from insertctl.controller.sl import judge
from insertctl.glance.base import Glance
from insertctl.units import mm_to_m


def direct_force_control(f_t: np.ndarray, kp: np.ndarray, dtheta: float) -> np.ndarray:
    """pi_f(f_t) = -K_p R_z f_t   # eq. (1)

    f_t: mean planar force of the push-down phase (N); kp: diagonal of K_p (m/N);
    dtheta: rotation from the frame f_t was measured in to the action frame (rad).
    """
    c, s = math.cos(dtheta), math.sin(dtheta)
    rotated = np.array([c * f_t[0] - s * f_t[1], s * f_t[0] + c * f_t[1]])
    return -kp * rotated


class DirectForceController(Controller):
    def __init__(self, params: DFCParams, models: dict | None = None) -> None:
        if params.kp_source == "trained":  # the loader has checked dfc_gain is in train.models
            kp_mm = (models or {})["dfc_gain"]["kp_mm_per_n"]
        else:
            kp_mm = params.kp_mm_per_n
        self.kp = np.array([mm_to_m(k) for k in kp_mm])
        self.max_step = mm_to_m(params.max_step_mm)
        self._source = params.kp_source
        self.classifier = judge(params, models)  # the episode's judge, or None (ground truth)

    def describe(self) -> str:
        return f"K_p = diag({self.kp[0] * 1e3:.3g}, {self.kp[1] * 1e3:.3g}) mm/N, {self._source}"

    def act(self, glance: Glance, rng: np.random.Generator) -> np.ndarray:
        return self.on_reading(glance.pushdown_force_xy, glance.flange_yaw)

    def on_reading(self, force_xy: np.ndarray, flange_yaw: float) -> np.ndarray:
        """The action from the push-down's planar force (N, sensor frame) and the wrist's yaw
        (rad): what a glance, or the glance environment's `info`, reports."""
        # The sensor frame is yawed with the wrist: R_z brings f_t into the hole frame.
        dxy = direct_force_control(force_xy, self.kp, flange_yaw)
        return clip_planar(np.array([dxy[0], dxy[1], 0.0]), self.max_step)
