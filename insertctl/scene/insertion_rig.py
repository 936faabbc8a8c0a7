"""The tactile paper's insertion pipeline in one pybullet world (Sec. III, IV, V-C): the peg
lying on the table is pivoted upright by the finger (`PivotRig`), grasped by the parallel
gripper on a floating wrist at a pose from a noisy vision estimate, optionally pushed in the
grasp (Tilted) and placed and grasped again (Regrasp), then carried over the hole and pushed
down under force control.

Frames: the wrist holds the palm with a force-limited JOINT_FIXED constraint (the core's
`FloatingWrist`); the palm is yawed 90° so that the fingers close along the world's y axis,
across the pivot's x–z plane. Its orientation is R_z(90°) R_x(φ): φ tilts the gripper in the
x–z plane. An upright peg tilted by ψ in that plane, grasped with φ, sits in the hand turned
by dθ = ψ − φ about the closing axis, the coordinate the pads report (`pad_views`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from insertctl import parts
from insertctl.scene.ft_sensor import FTSensor, to_sensor_frame
from insertctl.scene.hole import HoleGeometry, create_board
from insertctl.scene.pivot_rig import PivotRig
from insertctl.scene.scene import InvalidEpisode, configure_physics

PARK = (0.1, 0.0, 0.3)
PALM_MASS_KG = 0.3


def palm_orn(c, phi: float):
    return c.multiplyTransforms([0, 0, 0], c.getQuaternionFromEuler([0, 0, math.pi / 2]),
                                [0, 0, 0], c.getQuaternionFromEuler([phi, 0, 0]))[1]  # fmt: skip


def rot_x_palm(phi: float) -> np.ndarray:
    """R_z(90°) R_x(φ) as a matrix."""
    c, s = math.cos(phi), math.sin(phi)
    rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return rz @ rx


@dataclass
class PegState:
    centre: np.ndarray  # world, m
    tilt: float  # ψ: the peg's axis turned in the x–z plane from vertical, rad (+ towards +x)
    axis: np.ndarray


class InsertionRig:
    """Built once per worker and peg (the pivot plan, the board's geometry); `reset` rebuilds
    the world for every trial. Bullet's `restoreState` leaves contact caches behind, so a
    trial after another one would not be the same trial: a seeded trial must not depend on
    which trials its worker ran before."""

    def __init__(self, recipe, spec, client, plan) -> None:
        """`plan`: the peg's pivot plan (`insertctl.planner.pivot.plan_pivot`)."""

        self.c = client
        self.recipe, self.spec = recipe, spec
        p = self.p = recipe.kind.params
        self.dt = recipe.physics.timestep_s
        self.plan = plan
        self.L, self.W = spec.height_mm * 1e-3, spec.shape.width_mm * 1e-3
        hole = recipe.scene.hole
        self.hole_geo = HoleGeometry.for_shape(spec.shape, hole.clearance_for(spec) * 1e-3,
                                               hole.board_size_mm * 1e-3, hole.thickness_mm * 1e-3)  # fmt: skip
        self.hole_xy = np.array([p.hole_x_mm * 1e-3, 0.0])
        self.board_top = hole.thickness_mm * 1e-3
        self.board_half = hole.board_size_mm / 2 * 1e-3
        self.reset()

    def _build(self) -> None:
        c, p, recipe = self.c, self.p, self.recipe
        c.resetSimulation()
        configure_physics(c, recipe.physics, recipe.physics.timestep_s)
        self.pivot = PivotRig(c, self.spec, p.pivot_rig, p.pivot)
        for body in create_board(c, self.hole_geo, recipe.scene.hole.friction):
            c.resetBasePositionAndOrientation(body, [*self.hole_xy, self.board_top], [0, 0, 0, 1])
        # a parallel_jaw hand (`insertctl.scene.hand.ParallelJaw`) on a cartesian_wrist robot
        hand, robot = recipe.scene.hand, recipe.scene.robot
        self.gripper = parts.HANDS.get(hand.name).load()(c, hand.params, PARK, palm_orn(c, 0.0),
                                                         palm_mass=PALM_MASS_KG)  # fmt: skip
        self.wrist = parts.ROBOTS.get(robot.name).load()(robot.params)
        self.wrist.attach(c, self.gripper.body, [0, 0, 0], PARK, palm_orn(c, 0.0))
        self.peg = self.pivot.peg

    # ---- state -------------------------------------------------------------------------
    def reset(self) -> None:
        """A new world, as built: every trial starts the same."""
        self._build()
        self.target = (np.array(PARK), 0.0)  # the wrist's commanded palm position and φ
        self.time_s = 0.0

    def peg_state(self) -> PegState:
        pos, q = self.c.getBasePositionAndOrientation(self.peg)
        m = self.c.getMatrixFromQuaternion(q)
        axis = np.array([m[2], m[5], m[8]])  # the peg's length axis (its body z)
        if axis[2] < 0:
            axis = -axis
        return PegState(np.array(pos), math.atan2(axis[0], axis[2]), axis)

    def tilt_out_of_pads_deg(self) -> float:
        """The peg's axis turned out of the pads' plane (towards one pad), deg: a tilt that the
        pads' (dx, dz, dθ) does not hold, as a grasp on an edge leaves it."""
        _, palm_q = self.c.getBasePositionAndOrientation(self.gripper.body)
        closing = np.array(self.c.getMatrixFromQuaternion(palm_q)).reshape(3, 3)[:, 0]
        s = float(np.clip(self.peg_state().axis @ closing, -1.0, 1.0))
        return round(math.degrees(math.asin(s)), 4)

    def evaluate(self) -> dict:
        """The one definition of success: the peg's lowest point at least the kind's
        `full_depth_mm` below the board's top face, and within the board (a peg beside it, on
        the table, is as low)."""
        s = self.peg_state()
        tip = s.centre - s.axis * self.L / 2
        depth = self.board_top - tip[2]
        over = np.abs(tip[:2] - self.hole_xy).max() < self.board_half
        return {
            "success": bool(over and depth * 1e3 >= self.p.full_depth_mm),
            "depth_m": float(depth),
        }

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.c.stepSimulation()
        self.time_s += n * self.dt
        v, _ = self.c.getBaseVelocity(self.peg)
        if (
            not all(math.isfinite(x) for x in v)
            or max(abs(x) for x in v) > self.recipe.physics.max_speed_m_s
        ):
            raise InvalidEpisode("the peg moved at an exploding speed")

    # ---- wrist ---------------------------------------------------------------------------
    def palm_for(self, pads_centre, phi: float) -> np.ndarray:
        """The palm position that puts the pads' centre at `pads_centre` with tilt φ."""
        return np.asarray(pads_centre) + rot_x_palm(phi) @ np.array(
            [0, 0, self.gripper.pad_depth_m]
        )

    def move(self, palm, phi: float, speed_mm_s: float, max_force: float | None = None, settle_s: float = 0.1) -> None:  # fmt: skip
        """The wrist's reference from its last target to (palm, φ) at `speed_mm_s`, then
        `settle_s` still; `max_force` limits the wrist's push (force control)."""
        c = self.c
        force = max_force or self.recipe.scene.robot.params.free_space_force_n
        start, phi0 = self.target
        palm = np.asarray(palm, dtype=float)
        dist = float(np.linalg.norm(palm - start)) + abs(phi - phi0) * 0.05
        n = max(1, int(math.ceil(dist / (speed_mm_s * 1e-3) / self.dt)))
        for i in range(1, n + 1):
            a = i / n
            self.wrist.command(
                list(start + a * (palm - start)), palm_orn(c, phi0 + a * (phi - phi0)), force
            )
            self.step()
        self.target = (palm, phi)
        self.step(int(round(settle_s / self.dt)))

    def grasp_at(self, pads_centre, phi: float) -> None:
        """Open, come down from above to `pads_centre` with tilt φ, squeeze, lift 80 mm."""
        p = self.p
        above = np.asarray(pads_centre) + np.array([0, 0, 0.06])
        self.gripper.open()
        self.move(self.palm_for(above, phi), phi, p.move_speed_mm_s, settle_s=0.2)
        self.move(self.palm_for(pads_centre, phi), phi, p.approach_speed_mm_s, settle_s=0.1)
        self.gripper.close()
        self.step(int(round(p.squeeze_s / self.dt)))
        self.move(self.palm_for(np.asarray(pads_centre) + [0, 0, 0.08], phi), phi, p.move_speed_mm_s, settle_s=0.2)  # fmt: skip

    def push(self, degrees: float, sign: float) -> float:
        """The Tilted setting's disturbance (the human hand of the paper's Fig. 1c), imposed
        as its outcome: the peg is turned in the closed grasp by `degrees` about the closing
        axis through the pads' centre, then the grasp settles on it (a pushed peg's
        stick-slip turn in Bullet overshoots any target by tens of degrees). The turn the
        pads then report, deg."""
        c = self.c
        before = self.gripper.pad_views(self.peg)[0].theta_rad
        pos, q = c.getBasePositionAndOrientation(self.peg)
        ls = c.getLinkState(self.gripper.body, 0, computeForwardKinematics=1)
        ls1 = c.getLinkState(self.gripper.body, 1, computeForwardKinematics=1)
        centre = (np.array(ls[4]) + np.array(ls1[4])) / 2
        _, palm_q = c.getBasePositionAndOrientation(self.gripper.body)
        axis = np.array(c.getMatrixFromQuaternion(palm_q)).reshape(3, 3)[:, 0]  # palm x
        turn = c.getQuaternionFromAxisAngle(list(axis), math.radians(sign * degrees))
        new_pos = np.array(c.rotateVector(turn, list(np.array(pos) - centre))) + centre
        c.resetBasePositionAndOrientation(
            self.peg, list(new_pos), c.multiplyTransforms([0, 0, 0], turn, [0, 0, 0], q)[1]
        )
        c.resetBaseVelocity(self.peg, [0, 0, 0], [0, 0, 0])
        self.step(int(round(0.3 / self.dt)))
        return math.degrees(self.gripper.pad_views(self.peg)[0].theta_rad - before)

    def place(self) -> None:
        """Regrasp, first half: lower the peg onto the table under a force limit, loosen the
        grip so that the press turns it flat onto its base in the hand, open, and lift the
        gripper away. The peg stands where it was let go; the second half is a grasp at a
        new vision estimate."""
        p = self.p
        palm, _ = self.target
        down = palm.copy()
        down[2] -= 0.08 + 0.01  # below where it was grasped: it stops on the table
        self.move(down, 0.0, p.approach_speed_mm_s, max_force=p.place_force_n, settle_s=0.2)
        self.gripper.close(p.place_grip_force_n)
        self.step(int(round(0.4 / self.dt)))
        self.gripper.open()
        self.step(int(round(0.4 / self.dt)))
        palm_now, _ = self.target
        self.move(palm_now + [0, 0, 0.05], 0.0, p.move_speed_mm_s, settle_s=0.3)

    def hover_for(self, belief) -> tuple[np.ndarray, float]:
        """The pads' centre and tilt φ that put a peg sitting in the hand as `belief` (dx, dz
        mm, dθ deg) says upright and centred `hover_mm` above the hole."""
        dx, dz, dth = belief[0] * 1e-3, belief[1] * 1e-3, math.radians(belief[2])
        phi = -dth
        peg_centre = np.array([*self.hole_xy, self.board_top + self.p.hover_mm * 1e-3 + self.L / 2])
        return peg_centre - rot_x_palm(phi) @ np.array([0.0, dx, dz]), phi

    def insert(
        self, belief, rng: np.random.Generator, reread=None
    ) -> tuple[bool, float, float, dict]:
        """Carry the peg over the hole so that, if it sits in the hand as `belief` (dx, dz mm,
        dθ deg) says, it is upright and centred `hover_mm` above the board; then go down
        under force control. `reread`: called at the hover with no argument, a new belief
        read there, where the wrist corrects again before the descent (None: the one read).
        The wrist's F/T sensor (the core's: each sample the mean of the physics steps, plus
        bias and noise, at `scene.ft_sensor.rate_hz`) is read through the descent, tared on
        the hovering hand. (inserted, depth reached in mm, time to insert in s, a dict: the
        contact force's peak and mean along the wrist axis in N, and the true in-hand pose at
        the hover, `hover_dx_mm`, `hover_dz_mm`, `hover_dtheta_deg`, before any re-read, and its
        tilt out of the pads' plane, `hover_tilt_out_deg`.)"""
        hover = self.carry(belief)
        if reread is not None:
            self.correct(reread())
        descent = Descent(self, rng)
        descent.advance(descent.n_max)
        return descent.inserted, descent.depth_m * 1e3, descent.time_s, descent.forces() | hover

    def carry(self, belief) -> dict:
        """The wrist's turn and carry over the hole, then down to the hover, for a peg that
        sits in the hand as `belief` says; the true in-hand pose there (`hover_*`) and its
        tilt out of the pads' plane."""
        p = self.p
        pads, phi = self.hover_for(belief)
        self.move(self.palm_for(pads + [0, 0, 0.05], phi), phi, p.move_speed_mm_s, settle_s=0.2)
        self.move(self.palm_for(pads, phi), phi, p.approach_speed_mm_s, settle_s=0.3)
        self.hover_at = (pads, phi)
        v = self.gripper.pad_views(self.peg)[0]
        return {"hover_dx_mm": round(v.u_mm, 4), "hover_dz_mm": round(v.v_mm, 4),
                "hover_dtheta_deg": round(math.degrees(v.theta_rad), 4),
                "hover_tilt_out_deg": self.tilt_out_of_pads_deg()}  # fmt: skip

    def correct(self, belief) -> None:
        """At the hover: the wrist moves to the hover of a new belief (a second read)."""
        pads, phi = self.hover_at = self.hover_for(belief)
        self.move(self.palm_for(pads, phi), phi, self.p.approach_speed_mm_s, settle_s=0.3)


class Descent:
    """The descent under force control from the hover (`InsertionRig.carry`), physics step by
    physics step: the wrist's reference goes down at `insert_speed_mm_s` (times `fraction`)
    towards `full_depth_mm` + 5 mm below the hover's believed peg bottom, pushing with at most
    `insert_force_n`; the wrist's F/T sensor is read at its rate, tared on its first sample; the
    scene's `evaluate()` after every step. `advance(n)` plays n steps (the whole descent: the
    table's trial; a few: an environment's step)."""

    def __init__(self, rig: InsertionRig, rng: np.random.Generator) -> None:
        self.rig, self.rng = rig, rng
        p, c = rig.p, rig.c
        self.sensor = FTSensor(rig.recipe.scene.ft_sensor)
        self.per_sample = max(1, int(round(1.0 / (rig.recipe.scene.ft_sensor.rate_hz * rig.dt))))
        self.aim(*rig.hover_at)
        self.n_max = int(round(p.trial_s / rig.dt))
        self.speed = p.insert_speed_mm_s * 1e-3 * rig.dt
        self.acc, self.k, self.tare = np.zeros(6), 0, None
        self.force_samples: list[float] = []
        self.last_wrench: np.ndarray | None = None  # the latest F/T sample, sensor frame
        self.i, self.progress = 0, 0.0  # physics steps played; full-speed steps gone down
        self.depth_m, self.inserted = 0.0, False
        self.start = rig.time_s
        self.state, self.cid, self.c = c.getConstraintState, rig.wrist.constraint, c

    def aim(self, pads, phi) -> None:
        """Descend towards the hover (pads, φ) of a belief (a new belief mid-way: the wrist's
        reference turns and shifts to it at the depth reached)."""
        rig = self.rig
        p = rig.p
        self.goal = rig.palm_for(pads - [0, 0, (p.hover_mm + p.full_depth_mm + 5) * 1e-3], phi)
        self.top = rig.palm_for(pads, phi)  # where the wrist hovers for it
        self.orn = palm_orn(rig.c, phi)

    @property
    def done(self) -> bool:
        return self.inserted or self.i >= self.n_max

    @property
    def time_s(self) -> float:
        return self.rig.time_s - self.start

    def advance(self, n: int, fraction: float = 1.0) -> None:
        rig, p = self.rig, self.rig.p
        palm0, goal = self.top, self.goal
        span = max(1e-9, float(np.linalg.norm(goal - palm0)))
        for _ in range(n):
            if self.done:
                return
            self.progress += fraction
            a = min(1.0, self.progress * self.speed / span)
            rig.wrist.command(list(palm0 + a * (goal - palm0)), self.orn, p.insert_force_n)
            rig.step()
            self.i += 1
            self.acc += self.state(self.cid)
            self.k += 1
            if self.k == self.per_sample:
                sample = self.sensor.corrupt(
                    to_sensor_frame(self.c, list(self.acc / self.k), self.orn), self.rng
                )
                self.tare = sample[2] if self.tare is None else self.tare
                self.force_samples.append(sample[2] - self.tare)
                self.last_wrench = sample
                self.acc[:], self.k = 0.0, 0
            now = rig.evaluate()
            self.depth_m = now["depth_m"]
            if now["success"]:
                self.inserted = True

    def forces(self) -> dict:
        """The contact force's peak and mean along the wrist axis over the descent, N."""
        f = np.abs(self.force_samples) if self.force_samples else np.zeros(1)
        return {
            "contact_force_peak_n": round(float(f.max()), 3),
            "contact_force_mean_n": round(float(f.mean()), 3),
        }
