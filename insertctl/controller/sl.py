"""Supervised localisation, compliant-hand paper eq. (2): a_t = -ẽ_t = -f_sl(o_t).

The TCN estimates the error e = (x, y, theta) of the object in the hole frame from one encoded
glance; the action undoes it, bounded by the step limits. The insertion classifier (a second
TCN) decides when the episode ends.
"""

from __future__ import annotations

import numpy as np

from insertctl.controller.base import Controller, clip_planar
from insertctl.controller.params import SLParams
from insertctl.glance.base import Glance
from insertctl.model.tcn import TCNEstimator
from insertctl.units import deg_to_rad, mm_to_m


class InsertionClassifier:
    """The classifier TCN as the episode's judge: inside when P(in) >= threshold."""

    def __init__(self, model: dict, threshold: float = 0.5) -> None:
        self.estimator = TCNEstimator.from_model(model)
        self.threshold = threshold

    def inserted(self, glance: Glance) -> bool:
        return bool(self.estimator.probability(glance.encoded)[0] >= self.threshold)


def judge(params, models: dict | None):
    """The controller's insertion classifier, where its params name one."""
    name = getattr(params, "classifier", None)
    return InsertionClassifier((models or {})[name]) if name else None


class SupervisedController(Controller):
    def __init__(self, params: SLParams, models: dict | None = None) -> None:
        models = models or {}
        self.estimator = TCNEstimator.from_model(models[params.model])
        self.classifier = judge(params, models)
        self.max_step = mm_to_m(params.max_step_mm)
        self.max_yaw = deg_to_rad(params.max_yaw_step_deg)

    def describe(self) -> str:
        return "a = -f_sl(o), TCN" + (", classifier ends episodes" if self.classifier else "")

    def estimate(self, glance: Glance) -> np.ndarray:
        """ẽ_t in m, m, rad."""
        e = self.estimator.predict(glance.encoded)[0]
        return np.array([mm_to_m(e[0]), mm_to_m(e[1]), deg_to_rad(e[2])])

    def act(self, glance: Glance, rng: np.random.Generator) -> np.ndarray:
        a = -self.estimate(glance)  # eq. (2)
        a[2] = float(np.clip(a[2], -self.max_yaw, self.max_yaw))
        return clip_planar(a, self.max_step)
