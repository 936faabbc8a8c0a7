"""Finger perturbations (compliant-hand paper III-B, Fig. 3c): after the push-down each
finger in turn raises its tendon tension and releases it, so the compliant grasp moves and
tilts the object against the surface. Needs a hand with tendons (`model_o`)."""

from __future__ import annotations

import math

from insertctl.glance.base import PHASE_PRESS
from insertctl.glance.press import PressGlance


class FingerPerturbations(PressGlance):
    def explore(self, scene, target, record) -> None:
        p = self.p
        hand = scene.hand
        grasp = hand.grasp_tension()
        n = max(1, round(p.finger_period_s / scene.sample_dt))
        for finger in range(len(grasp)):
            for k in range(1, n + 1):
                rise = 0.5 * (1.0 - math.cos(2 * math.pi * k / n))  # 0 → 1 → 0
                tension = list(grasp)
                tension[finger] = grasp[finger] * (1.0 + p.tension_gain * rise)
                hand.set_tension(tension)
                record(PHASE_PRESS)
        hand.set_tension(grasp)
