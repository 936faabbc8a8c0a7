"""Arm tilts (compliant-hand paper III-B, Fig. 3b): after the push-down the wrist tilts back
and forth about the contact point, towards three directions in turn."""

from __future__ import annotations

import math

from insertctl.glance.base import PHASE_PRESS
from insertctl.glance.press import PressGlance
from insertctl.units import deg_to_rad, mm_to_m


class ArmTilts(PressGlance):
    def explore(self, scene, target, record) -> None:
        p = self.p
        c = scene.client
        _, yaw = scene.flange()
        base_orn = c.getQuaternionFromEuler([0, 0, yaw])
        # the pivot: the object's bottom centre at contact (where the push-down left it in the
        # hand), the contact point's approximation; the target stays press_depth below it, so
        # the wrist keeps pressing while it tilts
        depth = mm_to_m(p.press_depth_mm)
        reach = scene.hand.flange_to_grasp + scene.geom.height - scene.pushed_up()
        pivot = [target[0], target[1], target[2] + depth - reach]
        arm = [0.0, 0.0, reach - depth]
        n = max(1, round(p.tilt_period_s / scene.sample_dt))
        amp = deg_to_rad(p.tilt_deg)
        for direction in p.directions_deg:
            phi = deg_to_rad(direction) + yaw
            axis = [-math.sin(phi), math.cos(phi), 0.0]  # tilting towards phi
            for k in range(1, n + 1):
                angle = amp * math.sin(2 * math.pi * k / n)
                turn = c.getQuaternionFromAxisAngle(axis, angle)
                offset = c.rotateVector(turn, arm)
                pos = [pivot[0] + offset[0], pivot[1] + offset[1], pivot[2] + offset[2]]
                orn = c.multiplyTransforms([0, 0, 0], turn, [0, 0, 0], base_orn)[1]
                scene.command(pos, None, None, orn=orn)
                record(PHASE_PRESS)
