"""The glance loop's oracle (not in the paper): a ceiling.

Each move brings the object to the hole's pose from its true error, read from the simulation
when the move is made (after the glance's press and lift, so the object's shift in a
compliant grasp is accounted for), off by a Gaussian draw of the recipe's `noise_mm` and
`noise_deg`. With no noise its success is what the hand, the contact and the hole allow from
a perfect localisation; with the noise of a localisation model's measured error it stands
beside that model's row, and the gap between the two is the policy's share.
"""

from __future__ import annotations

import math

import numpy as np

from insertctl.controller.params import OracleParams
from insertctl.controller.resample import ResampleController
from insertctl.controller.sl import judge
from insertctl.glance.base import Glance
from insertctl.units import deg_to_rad, mm_to_m


def sigma_of(model: dict) -> tuple[float, float]:
    """(σ mm, σ deg) of a Gaussian aim error whose mean errors are a localisation TCN's on its
    held-out glances: the planar error of two independent N(0, σ²) axes has the mean
    σ·√(π/2) (a Rayleigh draw), the absolute yaw error σ·√(2/π)."""
    test = model.get("test") or {}
    if "pos_err_mm" not in test:
        raise ValueError(
            "noise_from: the model has no held-out localisation errors (not a localisation TCN)"
        )
    return (
        test["pos_err_mm"] / math.sqrt(math.pi / 2),
        test["orn_err_deg"] / math.sqrt(2 / math.pi),
    )


class OracleController(ResampleController):
    """The resampling collector's aim, with the hole's pose (plus noise) as its target."""

    continues_after_insertion = False

    def __init__(self, params: OracleParams, models: dict | None = None) -> None:
        noise_mm, noise_deg = params.noise_mm, params.noise_deg
        if params.noise_from:
            noise_mm, noise_deg = sigma_of(models[params.noise_from])
        self.sigma = np.array([mm_to_m(noise_mm), mm_to_m(noise_mm), deg_to_rad(noise_deg)])
        self.classifier = judge(params, models)  # the episode's judge, or None (ground truth)

    def bind(self, recipe) -> None:
        """Nothing of the recipe's uncertainty: the target is the hole."""

    def describe(self) -> str:
        s = self.sigma
        return (
            f"the true error, aim off by N(0, {s[0] * 1e3:g} mm) and N(0, {np.degrees(s[2]):g} deg)"
        )

    def act(self, glance: Glance, rng: np.random.Generator) -> np.ndarray:
        self.target = rng.standard_normal(3) * self.sigma
        return self.target - np.asarray(glance.error)
