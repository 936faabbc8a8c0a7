"""The push-down every glance primitive begins with (compliant-hand paper III-B), and the
glance's recording.

Push the object down towards the hole surface until the normal force reaches
`pushdown_force_n` (contact), hold it there, then run the primitive's exploration phase while
recording F/T at the sensor rate. Contact force is set through the wrist's force limit: with
the target below the surface, the contact force is the force limit (the payload is
compensated). The glance ends where it pressed: the caller checks success before lifting.

The observation o_t = b[t : t+N] is the N + 1 samples from the last descent sample through the
exploration (fixed N for a primitive), encoded into K bins (III-C). A glance that met no
surface (the object went down into the hole) encodes its descent instead.
"""

from __future__ import annotations

import math

import numpy as np

from insertctl.glance.base import (
    PHASE_DESCENT,
    PHASE_PUSHDOWN,
    PHASE_TARE,
    Glance,
    encode_bins,
)
from insertctl.units import mm_to_m

TARE_SAMPLES = 5


class PressGlance:
    """A primitive: push-down, then `explore` (subclasses), recorded as one glance."""

    def __init__(self, params) -> None:
        self.p = params

    def explore(self, scene, target, record) -> None:
        """The exploration phase, from the push-down's hold at `target` (flange position)."""
        raise NotImplementedError

    def run(self, scene) -> Glance:
        p = self.p
        pos, yaw = scene.flange()
        truth = scene.truth()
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

        # Push-down: descend until the normal force (drop of Fz below the tare) reaches the
        # threshold, or until the object's bottom, wherever earlier presses left it in the
        # hand, is max_descent below the surface (it went in)
        limit = p.pushdown_force_n
        bottom_z = pos[2] - scene.hover_z - scene.pushed_up() - mm_to_m(p.max_descent_mm)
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
        in_grasp = None
        explore_tilt = 0.0
        if contact:
            z_contact = scene.flange()[0][2]
            target = [pos[0], pos[1], z_contact - mm_to_m(p.press_depth_mm)]
            scene.command(target, None, limit)
            for _ in range(max(1, round(p.pushdown_hold_s / scene.sample_dt))):
                record(PHASE_PUSHDOWN)
            in_grasp = scene.in_grasp()  # loaded by the push-down
            roll0, pitch0 = in_grasp[3], in_grasp[4]

            def record_explore(phase: int) -> np.ndarray:
                nonlocal explore_tilt
                s = record(phase)
                now = scene.in_grasp()
                explore_tilt = max(explore_tilt, math.hypot(now[3] - roll0, now[4] - pitch0))
                return s

            self.explore(scene, target, record_explore)
            scene.command(target, yaw, limit)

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
            error=truth["error"],
            tilt=truth["tilt"],
            in_grasp=in_grasp if in_grasp is not None else scene.in_grasp(),
            explore_tilt=explore_tilt,
            inserted=bool(scene.evaluate()["success"]),
        )
