"""The pivot of the tactile paper, executed in pybullet (Sec. IV-A, Fig. 4): the peg lies on
the table (a rubber mat), and a finger pushes its far end face along the planned trajectory
(`insertctl.planner.pivot`); friction holds the pivot edge.

The finger is a sphere under the paper's indirect force control: a stiffness controller on a
position reference, F = K (p_ref − p) − D ṗ + m g, applied to the finger every physics step.
The reference is the planned contact point moved out by the finger's radius and in by
f_n / K along the face's normal, so that the spring presses with the planned normal force;
friction gives the tangential force. Open loop in time, as the plan is.

The plane of the plan is the world's x–z plane (pivot edge along y at the origin); the peg
turns by θ about −y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from insertctl.units import GRAVITY


class PivotRigParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    finger_radius_mm: float = Field(4.0, gt=0, le=20, description="The finger's tip sphere.")
    finger_mass_g: float = Field(20.0, gt=0, description="Mass of the finger's tip.")
    stiffness_n_m: float = Field(300.0, gt=0, description="K of the stiffness controller.")
    damping_ratio: float = Field(1.0, gt=0, description="D = 2 ζ √(K m).")
    hold_s: float = Field(
        0.5, ge=0, description="After the plan, the finger presses the standing peg down this long."
    )
    hold_force_n: float = Field(
        0.3, ge=0, description="The press that keeps the landed peg from toppling."
    )
    lift_s: float = Field(0.5, ge=0, description="Then the finger lifts 50 mm away in this time.")


@dataclass
class PivotRun:
    t_s: np.ndarray
    theta_planned: np.ndarray
    theta: np.ndarray  # the peg's executed turn about −y, per physics step
    final_tilt_deg: float  # the peg's axis from vertical at the end

    @property
    def upright(self) -> bool:
        return self.final_tilt_deg < 5.0


def peg_turn(client, peg: int) -> tuple[float, float]:
    """(θ about −y, tilt of the peg's axis from vertical, deg)."""
    _, q = client.getBasePositionAndOrientation(peg)
    m = client.getMatrixFromQuaternion(q)
    axis = np.array([m[2], m[5], m[8]])  # the peg's z axis (its length) in the world
    return math.atan2(axis[2], axis[0]), math.degrees(math.acos(min(1.0, max(-1.0, axis[2]))))


class PivotRig:
    """Table, the lying peg and the finger, in one client; `run` plays a plan."""

    def __init__(self, client, spec, params: PivotRigParams, pivot) -> None:
        """`pivot`: the plan's `PivotParams`, whose real friction coefficients (the table's,
        the finger's) the rig's bodies take."""
        self.c, self.p, self.spec = client, params, spec
        c = client
        L, W = spec.height_mm * 1e-3, spec.shape.width_mm * 1e-3
        self.L, self.W = L, W
        table = c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.3, 0.3, 0.02])
        self.table = c.createMultiBody(0, table, basePosition=[0.1, 0, -0.02])
        # the peg's length along its z axis (as the gripper's pads expect), lying along x
        peg = c.createCollisionShape(c.GEOM_BOX, halfExtents=[W / 2, W / 2, L / 2])
        lying = c.getQuaternionFromEuler([0, math.pi / 2, 0])
        self.peg = c.createMultiBody(
            spec.mass_g * 1e-3, peg, basePosition=[L / 2, 0, W / 2], baseOrientation=lying
        )
        r = params.finger_radius_mm * 1e-3
        finger = c.createCollisionShape(c.GEOM_SPHERE, radius=r)
        self.finger = c.createMultiBody(params.finger_mass_g * 1e-3, finger, basePosition=[L + r + 0.002, 0, W / 2])  # fmt: skip
        # Bullet multiplies the two bodies' coefficients: 1 on the peg leaves each pair's own
        c.changeDynamics(self.peg, -1, lateralFriction=1.0)
        # a finger on a wrist does not roll: an inertia that no contact can spin
        c.changeDynamics(self.finger, -1, localInertiaDiagonal=[1e3] * 3)
        # no sleeping: `restoreState` does not wake a body, and an external force on a
        # sleeping one (the finger parked after a long trial) does nothing
        for body in (self.peg, self.finger):
            c.changeDynamics(body, -1, activationState=c.ACTIVATION_STATE_DISABLE_SLEEPING)
        for body, mu in ((self.table, pivot.table_friction), (self.finger, pivot.finger_friction)):
            c.changeDynamics(body, -1, lateralFriction=mu)
        self.state = c.saveState()  # the rig's world as built

    def run(self, plan, timestep_s: float, restore: bool = True) -> PivotRun:
        """Play `plan`: each step the finger's reference is the planned contact on the peg's
        far end face at the planned pose, with the planned force added as a spring offset,
        F_plan / K (indirect force control), open loop in time. Then the finger presses
        the standing peg down with `hold_force_n` and lifts away."""
        c, p = self.c, self.p
        if restore:  # (a world with more bodies than the rig's restores its own state)
            c.restoreState(self.state)
        r = p.finger_radius_mm * 1e-3
        m = p.finger_mass_g * 1e-3
        k, d = p.stiffness_n_m, 2 * p.damping_ratio * math.sqrt(p.stiffness_n_m * m)
        end = plan.t_s[-1]
        steps = int(round(end / timestep_s))
        hold = int(round(p.hold_s / timestep_s))
        lift = int(round(p.lift_s / timestep_s))
        times = np.arange(steps + hold + lift + 1) * timestep_s
        thetas = np.empty(len(times))
        weight = m * GRAVITY
        L = plan.length_m
        top = None
        for i, t in enumerate(times):
            if t <= end:
                theta_r, s_c, gap, f_n, f_t = (float(np.interp(t, plan.t_s, x)) for x in
                    (plan.theta, plan.s_m, plan.gap_m, plan.f_n, plan.f_t))  # fmt: skip
                cs, sn = math.cos(theta_r), math.sin(theta_r)
                bx = L + gap + r - f_n / k  # the finger's centre, pressed in by f_n / K
                by = s_c + f_t / k  # and pulled along the face by f_t / K
                rx, rz = cs * bx - sn * by, sn * bx + cs * by
                top = (rx, rz)
            elif i <= steps + hold:
                rx, rz = top[0], top[1] - p.hold_force_n / k  # press the standing peg down
            else:
                rx, rz = top[0], top[1] + 0.05 * (i - steps - hold) / max(lift, 1)
            pos, _ = c.getBasePositionAndOrientation(self.finger)
            vel, _ = c.getBaseVelocity(self.finger)
            force = [k * (rx - pos[0]) - d * vel[0], -k * pos[1] - d * vel[1],
                     k * (rz - pos[2]) - d * vel[2] + weight]  # fmt: skip
            c.applyExternalForce(self.finger, -1, force, pos, c.WORLD_FRAME)
            c.stepSimulation()
            thetas[i] = peg_turn(c, self.peg)[0]
        planned = np.interp(times, plan.t_s, plan.theta)
        return PivotRun(times, planned, thetas, peg_turn(c, self.peg)[1])
