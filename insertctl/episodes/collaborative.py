"""Continuous-control episodes of the collaborative paper (Sec. V), on `PegOnArm`:

- `demonstration`: the reference orientation is the hole's perturbed by a uniform random
  rotation about x and y (V-B); the robot prepares (spiral search, V-A), then its stiffness
  drops and a simulated teacher turns the peg towards the hole axis while the robot keeps
  pushing gently. The wrench φ and the peg's angular velocity ω are recorded at 100 Hz.
- `insertion`: after the same preparation, the reference orientation turns with ω̂ from a
  scheme (A–E, `insertctl.controller.orientation`) at 100 Hz until the peg is fully in or the
  trial's time is up (V-C).

The teacher stands for the human of Fig. 1: a proportional-integral corrective torque on the
end-effector towards the hole axis, computed from what it saw `teacher_delay_s` ago (reaction
time), with Gaussian noise and a torque limit (the integral stops growing at the limit).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from insertctl.controller.orientation import Scheme, rotate_by
from insertctl.controller.spiral import SpiralParams, SpiralSearch

HOLE_AXIS = np.array([0.0, 0.0, -1.0])  # the peg's axis points down, tip first


@dataclass(frozen=True)
class CollaborativeSettings:
    physics_hz: float = 300.0  # a multiple of the control rate: samples every 3rd step
    control_hz: float = 100.0
    perturbation_deg: float = 20.0
    stiffness_n_m: float = 400.0
    stiffness_nm_rad: float = 2.0
    demo_stiffness_n_m: float = 100.0
    demo_stiffness_nm_rad: float = 0.5
    push_force_n: float = 2.0
    settle_s: float = 8.0
    start_height_mm: float = 5.0
    full_depth_mm: float = 20.0
    trial_s: float = 20.0
    teacher_gain_nm_rad: float = 6.0
    teacher_integral_nm_rad_s: float = 6.0
    teacher_delay_s: float = 0.2
    teacher_noise_nm: float = 0.02
    teacher_limit_nm: float = 1.0


def peg_axis(scene) -> np.ndarray:
    q = scene.client.getBasePositionAndOrientation(scene.peg)[1]
    return np.array(scene.client.getMatrixFromQuaternion(q))[[2, 5, 8]]


def axis_error(axis: np.ndarray) -> np.ndarray:
    """The rotation vector that turns the peg's axis onto the hole's."""
    cross = np.cross(axis, HOLE_AXIS)
    s = float(np.linalg.norm(cross))
    angle = math.atan2(s, float(axis @ HOLE_AXIS))
    return cross * (angle / s) if s > 1e-12 else np.zeros(3)


def perturbed_orientation(scene, rng: np.random.Generator, max_deg: float) -> tuple:
    """R_r = R_f R_h, R_f uniform about x and y within ±max_deg (V-B)."""
    ax, ay = np.radians(rng.uniform(-max_deg, max_deg, size=2))
    return perturbed_by(scene, ax, ay)


def perturbed_by(scene, ax: float, ay: float) -> tuple:
    c = scene.client
    turn = c.getQuaternionFromEuler([float(ax), float(ay), 0.0])
    return c.multiplyTransforms([0, 0, 0], turn, [0, 0, 0], scene.down)[1]


def prepare(scene, orn, s: CollaborativeSettings) -> bool:
    """Settle above the start with the given reference orientation, then V-A's search."""
    if s.physics_hz % s.control_hz:
        raise ValueError("physics_hz must be a multiple of control_hz")
    dt = 1.0 / s.physics_hz
    scene.client.setTimeStep(dt)
    scene.arm.set_gains(s.stiffness_n_m, s.stiffness_nm_rad)
    start = np.array([*scene.start_xy, scene.top_z + s.start_height_mm * 1e-3])
    scene.set_tip_reference(start, orn)
    for _ in range(int(s.settle_s / dt)):
        scene.step()
    search = SpiralSearch(SpiralParams(), start, s.stiffness_n_m)
    t = 0.0
    while search.phase not in ("found", "timeout", "no_contact"):
        scene.set_tip_reference(search.reference(t, scene.wrench()), orn)
        scene.step()
        t += dt
    return search.phase == "found"


def _push_reference(scene, orn, ref_xy, k_trans: float, push_n: float) -> None:
    """Keep the reference push/k below the tip, at the found x-y: a gentle constant push."""
    scene.set_tip_reference([*ref_xy, scene.tip()[2] - push_n / k_trans], orn)


class Teacher:
    def __init__(self, s: CollaborativeSettings, rng: np.random.Generator) -> None:
        self.s, self.rng = s, rng
        self.seen: deque[np.ndarray] = deque()
        self.delay_steps = max(0, round(s.teacher_delay_s * s.physics_hz))
        self.integral = np.zeros(3)

    def torque(self, axis: np.ndarray) -> np.ndarray:
        s, dt = self.s, 1.0 / self.s.physics_hz
        self.seen.append(axis_error(axis))
        err = self.seen.popleft() if len(self.seen) > self.delay_steps else np.zeros(3)
        out = s.teacher_gain_nm_rad * err + s.teacher_integral_nm_rad_s * self.integral
        norm = float(np.linalg.norm(out))
        if norm < s.teacher_limit_nm:
            self.integral += err * dt
        else:
            out *= s.teacher_limit_nm / norm
        return out + self.rng.normal(0.0, s.teacher_noise_nm, size=3)


def _sense(scene) -> tuple[np.ndarray, np.ndarray]:
    """(φ: the wrist wrench, base frame; ω: the peg's angular velocity, base frame)."""
    return scene.wrench(), np.array(scene.client.getBaseVelocity(scene.peg)[1])


def demonstration(scene, rng: np.random.Generator, s: CollaborativeSettings):
    """Rows (t_s, φ ×6, ω ×3) at the control rate; and whether the peg went fully in."""
    orn = perturbed_orientation(scene, rng, s.perturbation_deg)
    rows: list[list[float]] = []
    if not prepare(scene, orn, s):
        return rows, False
    scene.arm.set_gains(s.demo_stiffness_n_m, s.demo_stiffness_nm_rad)
    ref_xy = scene.tip()[:2].copy()
    teacher = Teacher(s, rng)
    per_sample = round(s.physics_hz / s.control_hz)
    dt = 1.0 / s.physics_hz
    try:
        for k in range(int(s.trial_s * s.physics_hz)):
            scene.arm.external = (np.zeros(3), teacher.torque(peg_axis(scene)))
            _push_reference(scene, orn, ref_xy, s.demo_stiffness_n_m, s.push_force_n)
            scene.step()
            if k % per_sample == 0:
                phi, omega = _sense(scene)
                rows.append([(k + 1) * dt, *phi, *omega])  # sensed after the step
            if scene.depth() * 1e3 >= s.full_depth_mm:
                return rows, True
        return rows, False
    finally:
        scene.arm.external = None


@dataclass
class InsertionResult:
    found: bool
    inserted: bool
    time_s: float
    force_norm_mean_n: float
    torque_norm_mean_nm: float
    trace: list[list[float]]  # (t_s, fx, fy, fz, tx, ty, tz) at the control rate


def insertion(scene, scheme: Scheme, orn, rng: np.random.Generator, s: CollaborativeSettings):
    """V-C: prepare, then adapt the reference orientation with the scheme's ω̂ at 100 Hz."""
    if not prepare(scene, orn, s):
        return InsertionResult(False, False, s.trial_s, math.nan, math.nan, [])
    ref_xy = scene.tip()[:2].copy()
    per_sample = round(s.physics_hz / s.control_hz)
    dt, dt_control = 1.0 / s.physics_hz, 1.0 / s.control_hz
    trace = []
    for k in range(int(s.trial_s * s.physics_hz)):
        if k % per_sample == 0:
            phi = scene.wrench()
            orn = rotate_by(orn, scheme(phi, rng), dt_control, scene.client)
            trace.append([k * dt, *phi])
        _push_reference(scene, orn, ref_xy, s.stiffness_n_m, s.push_force_n)
        scene.step()
        if scene.depth() * 1e3 >= s.full_depth_mm:
            return _result(True, (k + 1) * dt, trace)
    return _result(False, s.trial_s, trace)


def _result(inserted: bool, t: float, trace) -> InsertionResult:
    w = np.array(trace)[:, 1:] if trace else np.zeros((1, 6))
    return InsertionResult(
        True,
        inserted,
        t,
        float(np.linalg.norm(w[:, :3], axis=1).mean()),
        float(np.linalg.norm(w[:, 3:], axis=1).mean()),
        trace,
    )
