"""Vertical press (compliant-hand paper III-B, Fig. 3a): after the push-down, press harder
and softer (a sine about the middle of the low and high forces) for `press_duration_s`."""

from __future__ import annotations

import math

from insertctl.glance.base import PHASE_PRESS
from insertctl.glance.press import PressGlance


class VerticalPress(PressGlance):
    def explore(self, scene, target, record) -> None:
        p = self.p
        n_press = max(1, round(p.press_duration_s / scene.sample_dt))
        mid, amp = (
            (p.press_force_high_n + p.press_force_low_n) / 2,
            (p.press_force_high_n - p.press_force_low_n) / 2,
        )
        for k in range(n_press):
            # from the middle level: harder first, then softer
            force = mid + amp * math.sin(2 * math.pi * (k * scene.sample_dt) / p.press_period_s)
            scene.command(target, None, force)
            record(PHASE_PRESS)
