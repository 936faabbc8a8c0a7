"""Vertical press (compliant-hand paper III-B, Fig. 3a).

Push the object down towards the hole surface until the normal force reaches
`pushdown_force_n`, hold, then press harder and softer (a cosine between the low and high
forces) for `press_duration_s`, recording F/T throughout. The glance ends where it pressed: the caller checks
success before lifting. Contact force is set through the
wrist's force limit: with the target below the surface, the contact force is
weight + force limit.
"""

from __future__ import annotations

import math

import numpy as np

from insertctl.glance.base import (
    PHASE_DESCENT,
    PHASE_PRESS,
    PHASE_PUSHDOWN,
    PHASE_TARE,
    Glance,
    encode_bins,
)
from insertctl.glance.params import VerticalPressParams
from insertctl.units import mm_to_m

TARE_SAMPLES = 5


class VerticalPress:
    def __init__(self, params: VerticalPressParams) -> None:
        self.p = params

    def run(self, scene) -> Glance:
        p = self.p
        pos, yaw = scene.flange()
        samples: list[np.ndarray] = []
        phases: list[int] = []

        def record(phase: int) -> np.ndarray:
            s = scene.tick()
            samples.append(s)
            phases.append(phase)
            return s

        scene.command(pos, yaw, scene.robot.params.free_space_force_n)
        for _ in range(TARE_SAMPLES):
            record(PHASE_TARE)
        tare = np.mean(samples, axis=0)

        # Push-down: descend until the normal force (drop of Fz below the tare) reaches the threshold.
        limit = p.pushdown_force_n
        bottom_z = pos[2] - scene.hover_z - mm_to_m(p.max_descent_mm)
        step = mm_to_m(p.descent_speed_mm_s) * scene.sample_dt
        z = pos[2]
        contact = False
        while z > bottom_z:
            z -= step
            scene.command([pos[0], pos[1], z], None, limit)
            s = record(PHASE_DESCENT)
            if tare[2] - s[2] >= 0.8 * p.pushdown_force_n:
                contact = True
                break
        pushdown_from = len(samples)
        if contact:
            z_contact = scene.flange()[0][2]
            target = [pos[0], pos[1], z_contact - mm_to_m(p.press_depth_mm)]
            scene.command(target, None, limit)
            for _ in range(max(1, round(p.pushdown_hold_s / scene.sample_dt))):
                record(PHASE_PUSHDOWN)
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

        tared = np.asarray(samples) - tare
        phase_arr = np.asarray(phases, dtype=np.int8)
        push = tared[(phase_arr == PHASE_PUSHDOWN)]
        if not len(push):
            push = tared[phase_arr == PHASE_DESCENT][-1:]
        contact_part = tared[pushdown_from - 1 :] if contact else tared[phase_arr == PHASE_DESCENT]
        return Glance(
            samples=tared,
            phases=phase_arr,
            encoded=encode_bins(contact_part, p.n_bins),
            pushdown_force_xy=push[:, :2].mean(axis=0),
            flange_yaw=yaw,
            contact=contact,
            duration_s=len(samples) * scene.sample_dt,
        )
