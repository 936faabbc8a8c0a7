"""A torque-controlled 7-DoF arm (pybullet's KUKA iiwa, standing for the collaborative paper's
Barrett WAM) under Cartesian impedance control, eqs. (5)–(6) of that paper:

    τ = Jᵀ(−K x̃ − D ẋ̃) + g(q) (+ Coriolis)                                    eq. (5)
    x̃ = (p − p_r,  angleaxis(R_rᵀ R) expressed in the base frame)             eq. (6)

with K = diag(k_p ×3, k_o ×3) and D = 2√K element-wise (the paper's damping ratio of 2).
g(q) and the Coriolis terms come from pybullet's inverse dynamics at zero acceleration; a
null-space posture term keeps the elbow where it started. The law runs every physics step in
a few batched calls (joint states, one link state, one Jacobian, one inverse dynamics, one
torque command).

Frames: the base frame is the world frame (the arm stands at the origin). The flange is link 6
(the last), `FLANGE_OFFSET_M` along its z axis from the link frame; J is taken at the flange.

Prototype findings this follows (pitfalls): pybullet's Jacobian and inverse dynamics crash on
numpy arguments (lists are passed), the Jacobian's point is relative to the link's centre of
mass, the URDF's joint damping must be removed in torque mode, and the tool-roll link's inertia
is raised to 0.01 kg·m² (motor and sensor) or the roll axis is unstable at D_o = 2√2.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

FLANGE_LINK = 6
FLANGE_OFFSET_M = (0.0, 0.0, 0.045)
JOINTS = list(range(7))
# a pose with the flange pointing down over the work space (rad), away from singularities
HOME_Q = (0.0, 0.6, 0.0, -1.3, 0.0, 1.25, 0.0)


class ImpedanceParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    stiffness_n_m: float = Field(400.0, ge=0, description="Translational stiffness k_p (eq. 5).")
    stiffness_nm_rad: float = Field(2.0, ge=0, description="Rotational stiffness k_o (eq. 5).")
    damping_factor: float = Field(
        2.0, ge=0, description="D = factor·√K element-wise (the paper: 2)."
    )
    null_space_gain_nm_rad: float = Field(
        2.0,
        ge=0,
        description="Posture spring towards the starting joint angles, in J's null space.",
    )
    tool_roll_inertia_kgm2: float = Field(
        0.01, gt=0, description="Inertia of the last link (motor and sensor); see the notes."
    )


def angle_axis(q_err) -> np.ndarray:
    """The rotation vector (axis × angle, angle in [0, π]) of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q_err
    if w < 0:  # the shorter way round
        x, y, z, w = -x, -y, -z, -w
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return np.array([2 * x, 2 * y, 2 * z])
    angle = 2 * math.atan2(s, w)
    return np.array([x, y, z]) * (angle / s)


class TorqueArm(Protocol):
    """An arm driven by joint torques under a Cartesian impedance law (capability
    `torque_controlled`): what the collaborative kind's peg-on-arm scene calls. Built as
    `cls(client, params)`, its params with `stiffness_n_m`."""

    body: int
    params: BaseModel
    external: tuple | None  # a wrench on the flange for the next steps (the teacher's hand)
    payload: tuple | None

    def reset(self) -> None: ...

    def set_gains(self, k_trans: float, k_rot: float) -> None: ...

    def set_reference(self, pos, orn) -> None: ...

    def flange_pose(self) -> tuple[np.ndarray, tuple]: ...

    def step(self) -> None: ...


class ImpedanceArm(TorqueArm):
    """Builds the arm in a client and computes the law. `step()` applies the torques for the
    next physics step; the caller steps the simulation."""

    def __init__(self, client, params: ImpedanceParams, q0=HOME_Q) -> None:
        import pybullet_data

        self.client, self.params = client, params
        client.setAdditionalSearchPath(pybullet_data.getDataPath())
        self.body = client.loadURDF("kuka_iiwa/model.urdf", useFixedBase=True)
        for j in JOINTS:
            client.resetJointState(self.body, j, q0[j])
            client.changeDynamics(
                self.body, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0
            )
        inertia = params.tool_roll_inertia_kgm2
        client.changeDynamics(self.body, FLANGE_LINK, localInertiaDiagonal=[inertia] * 3)
        client.setJointMotorControlArray(
            self.body, JOINTS, client.VELOCITY_CONTROL, forces=[0.0] * 7
        )
        self.q0 = np.array(q0, dtype=float)
        self.zeros = [0.0] * 7
        self.payload: tuple[float, float] | None = None  # tool (mass kg, COM m along flange z)
        # the Jacobian's point is relative to the link's centre of mass: the flange there
        ls = client.getLinkState(self.body, FLANGE_LINK)
        inv_pos, inv_orn = client.invertTransform(ls[2], ls[3])
        self.jacobian_point = list(
            client.multiplyTransforms(inv_pos, inv_orn, FLANGE_OFFSET_M, [0, 0, 0, 1])[0]
        )
        self.flange_offset = np.array(FLANGE_OFFSET_M)
        self.reset()

    def reset(self) -> None:
        """The law's settings as built: recipe gains, reference at the flange, no external
        wrench. (The joints are reset by the caller, with Bullet's state.)"""
        self.set_gains(self.params.stiffness_n_m, self.params.stiffness_nm_rad)
        pos, orn = self.flange_pose()
        self.set_reference(pos, orn)
        # (force, torque) at the flange, world frame: a test's push, the simulated teacher
        self.external: tuple | None = None

    # ---- settings ------------------------------------------------------------------------
    def set_gains(self, k_trans: float, k_rot: float) -> None:
        k = np.array([k_trans] * 3 + [k_rot] * 3)
        self.K = k
        self.D = self.params.damping_factor * np.sqrt(k)

    def set_reference(self, pos, orn) -> None:
        self.ref_pos = np.asarray(pos, dtype=float)
        self.ref_orn = tuple(float(v) for v in orn)

    # ---- state ---------------------------------------------------------------------------
    def joint_state(self) -> tuple[list[float], list[float]]:
        states = self.client.getJointStates(self.body, JOINTS)
        return [s[0] for s in states], [s[1] for s in states]

    def _link(self):
        return self.client.getLinkState(
            self.body, FLANGE_LINK, computeLinkVelocity=1, computeForwardKinematics=1
        )

    def flange_pose(self) -> tuple[np.ndarray, tuple]:
        ls = self._link()
        pos, orn = self.client.multiplyTransforms(ls[4], ls[5], FLANGE_OFFSET_M, [0, 0, 0, 1])
        return np.array(pos), orn

    # ---- the law -------------------------------------------------------------------------
    def wrench_error(self, pos, orn) -> np.ndarray:
        """x̃ of eq. (6): position error and the rotation vector of R_rᵀR, in the base frame.
        R_r angleaxis(R_rᵀR) = angleaxis(R R_rᵀ), so the rotation part is taken from the
        quaternion q ⊗ q_r⁻¹ directly (plain-Python quaternion maths: no calls, no arrays)."""
        x, y, z, w = orn
        a, b, c, d = self.ref_orn
        a, b, c = -a, -b, -c  # q_r⁻¹ (unit quaternion)
        rel = (
            w * a + x * d + y * c - z * b,
            w * b - x * c + y * d + z * a,
            w * c + x * b - y * a + z * d,
            w * d - x * a - y * b - z * c,
        )
        err = np.empty(6)
        err[:3] = np.asarray(pos) - self.ref_pos
        err[3:] = angle_axis(rel)
        return err

    def torques(self) -> np.ndarray:
        c = self.client
        states = c.getJointStates(self.body, JOINTS)
        q = [s[0] for s in states]
        qd_list = [s[1] for s in states]
        qd = np.array(qd_list)
        ls = c.getLinkState(self.body, FLANGE_LINK, computeForwardKinematics=1)
        rot = np.array(c.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
        pos = rot @ self.flange_offset
        pos += ls[4]
        self._flange_pos = pos  # where `step` applies an external wrench, this same state
        j_lin, j_ang = c.calculateJacobian(
            self.body, FLANGE_LINK, self.jacobian_point, q, self.zeros, self.zeros
        )
        jac = np.array((*j_lin, *j_ang))
        wrench = -self.K * self.wrench_error(pos, ls[5]) - self.D * (jac @ qd)
        if self.payload is not None:  # carry the tool's weight: lift at its centre of mass
            mass, along = self.payload
            lift = mass * 9.81
            wrench[2] += lift
            wrench[3] += rot[1, 2] * along * lift  # lever × (0, 0, lift), lever along z
            wrench[4] -= rot[0, 2] * along * lift
        if self.params.null_space_gain_nm_rad > 0:
            k_n = self.params.null_space_gain_nm_rad
            posture = k_n * (self.q0 - q) - 2 * math.sqrt(k_n) * qd
            # (I − Jᵀ (J Jᵀ)⁻¹ J) posture: the part that moves no end-effector coordinate,
            # folded into the one Jᵀ product: Jᵀ (wrench − (J Jᵀ)⁻¹ J posture) + posture
            wrench -= np.linalg.solve(jac @ jac.T, jac @ posture)
            tau = jac.T @ wrench
            tau += posture
        else:
            tau = jac.T @ wrench
        tau += c.calculateInverseDynamics(self.body, q, qd_list, self.zeros)
        return tau

    def step(self) -> None:
        """Torques for the next physics step (and any external wrench of a test or teacher)."""
        c = self.client
        c.setJointMotorControlArray(
            self.body, JOINTS, c.TORQUE_CONTROL, forces=self.torques().tolist()
        )
        if self.external is not None:
            force, torque = self.external
            pos = self._flange_pos
            c.applyExternalForce(self.body, FLANGE_LINK, list(force), list(pos), c.WORLD_FRAME)
            c.applyExternalTorque(self.body, FLANGE_LINK, list(torque), c.WORLD_FRAME)
