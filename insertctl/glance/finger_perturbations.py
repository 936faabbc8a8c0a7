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
        fingers = len(hand.grasp_tension())
        n = max(1, round(p.finger_period_s / scene.sample_dt))
        for finger in range(fingers):
            for k in range(1, n + 1):
                rise = 0.5 * (1.0 - math.cos(2 * math.pi * k / n))  # 0 → 1 → 0
                extra = [0.0] * fingers
                extra[finger] = p.tension_gain * rise
                hand.perturb(extra)
                record(PHASE_PRESS)
        hand.perturb([0.0] * fingers)
