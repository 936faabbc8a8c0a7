"""A round peg held rigidly at the flange of the impedance-controlled arm, over a hole board:
the scene of the collaborative paper (Sec. V). The hole stands in a fixed frame with its axis
vertical, its top face at `top_z`, right below the arm's home flange position.

The peg is a Bullet cylinder primitive welded to the flange (a JOINT_FIXED constraint: the
rigid holder); the weld's reaction is the wrist wrench. Collisions between the arm's links and
the peg or the board are off: only the peg touches the board. The peg's weight is carried by
payload compensation (Jᵀ of its weight at its centre of mass added to the arm's torques), as a
real controller with a known tool does.
"""

from __future__ import annotations

import numpy as np

from insertctl import parts
from insertctl.objects.spec import Cylinder
from insertctl.scene.hole import HoleGeometry, create_board
from insertctl.scene.impedance_arm import FLANGE_LINK, ImpedanceParams
from insertctl.scene.scene import InvalidEpisode

# the weld's parent frame is the flange link's centre of mass, 0.02 m up the link's z axis
_COM_TO_FLANGE_M = 0.025


class PegOnArm:
    def __init__(
        self,
        client,
        params: ImpedanceParams,
        *,
        diameter_m: float,
        length_m: float,
        mass_kg: float,
        friction: float,
        clearance_m: float,
        construction: str = "box_ring",
        ring_boxes: int = 96,
        hole_offset_m: tuple[float, float] = (0.0, 0.0),
        top_z: float = 0.30,
        board_size_m: float = 0.12,
        board_thickness_m: float = 0.03,
        board_friction: float = 1.0,
        max_speed_m_s: float = 2.0,
        success_depth_m: float,
        arm: str = "kuka_iiwa",
    ) -> None:
        """`arm`: a torque_controlled robot of the registry, built as `cls(client, params)`;
        `success_depth_m`: how deep the tip must go for `evaluate` to call it inserted."""

        c = self.client = client
        self.arm = parts.ROBOTS.get(arm).load()(client, params)
        self.success_depth = success_depth_m
        self.length, self.mass = length_m, mass_kg
        flange, self.down = self.arm.flange_pose()
        self.hole_xy = np.array([flange[0] + hole_offset_m[0], flange[1] + hole_offset_m[1]])
        self.start_xy = np.array(flange[:2])
        self.top_z = top_z
        shape = Cylinder(type="cylinder", diameter_mm=diameter_m * 1e3)
        hole = HoleGeometry.for_shape(
            shape, clearance_m, board_size_m, board_thickness_m, construction, ring_boxes
        )
        self.board = create_board(client, hole, board_friction)
        self.hole_radius = diameter_m / 2 + clearance_m / 2
        self.max_speed = max_speed_m_s
        self.steps = 0
        self.holder_torque: list[float] | None = None  # on the peg, below the sensor (world)
        self.found = False  # the last search found the hole
        self.found_in_hole = False  # ... and part of the peg's end face was in it then
        self.radius = diameter_m / 2
        # the wrist sensor: the mean of the weld's per-step readings since the last sample,
        # then bias and noise (`insertctl.scene.ft_sensor`); None reads the last step alone
        self.sensor = None
        self.sensor_rng: np.random.Generator | None = None
        self._sum = [0.0] * 6
        self._count = 0
        self.tare_offset = np.zeros(6)  # the reading zeroed by `tare` (none until then)
        for body in self.board:
            c.resetBasePositionAndOrientation(body, [*self.hole_xy, top_z], [0, 0, 0, 1])
        centre = c.multiplyTransforms(flange, self.down, [0, 0, length_m / 2], [0, 0, 0, 1])[0]
        col = c.createCollisionShape(c.GEOM_CYLINDER, radius=diameter_m / 2, height=length_m)
        self.peg = c.createMultiBody(mass_kg, col, basePosition=centre, baseOrientation=self.down)
        c.changeDynamics(self.peg, -1, lateralFriction=friction, restitution=0.0)
        # Bullet's cylinder: a core shrunk by this margin, swept by a sphere of it (edges
        # rounded by it); `insertctl.episodes.collaborative.end_face_in_hole` reads it
        self.peg_margin = float(c.getDynamicsInfo(self.peg, -1)[-1])
        self.weld = c.createConstraint(
            self.arm.body, FLANGE_LINK, self.peg, -1, c.JOINT_FIXED, [0, 0, 0],
            [0, 0, _COM_TO_FLANGE_M + length_m / 2], [0, 0, 0],
        )  # fmt: skip
        c.changeConstraint(self.weld, maxForce=2000)
        for link in range(-1, 7):
            c.setCollisionFilterPair(self.arm.body, self.peg, link, -1, 0)
            for body in self.board:
                c.setCollisionFilterPair(self.arm.body, body, link, -1, 0)
        self.arm.payload = (mass_kg, length_m / 2)

    def place_hole(self, offset_m) -> None:
        """Move the board so that the hole's centre is `offset_m` (x, y) off the start."""
        self.hole_xy = self.start_xy + np.asarray(offset_m, dtype=float)
        for body in self.board:
            self.client.resetBasePositionAndOrientation(
                body, [*self.hole_xy, self.top_z], [0, 0, 0, 1]
            )

    def reset(self, state_id: int) -> None:
        """Back to the state saved right after building (`client.saveState()`): bodies,
        velocities and contacts from Bullet, the law's settings here."""
        self.client.restoreState(stateId=state_id)
        self.arm.reset()
        self.holder_torque = None
        self.found = self.found_in_hole = False
        self._sum, self._count = [0.0] * 6, 0
        self.tare_offset = np.zeros(6)
        self.place_hole((0.0, 0.0))
        self.steps = 0

    @property
    def time_s(self) -> float:
        return self.steps * self.client.getPhysicsEngineParameters()["fixedTimeStep"]

    def check_speed(self) -> None:
        """An exploding state (the peg faster than the recipe's limit, or NaN) ends the
        episode as invalid."""

        v = np.asarray(self.client.getBaseVelocity(self.peg)[0])
        speed = float(np.linalg.norm(v))
        if not speed <= self.max_speed:
            raise InvalidEpisode(f"peg speed {speed:.3g} m/s over {self.max_speed:g}")

    # ---- reference and state, in terms of the peg tip (centre of its bottom face) -----------
    def set_tip_reference(self, tip, orn) -> None:
        axis = np.array(self.client.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
        self.arm.set_reference(np.asarray(tip, dtype=float) - self.length * axis, orn)

    def held_m(self, held_mm: float | None) -> float:
        """How far up the peg's axis from its tip a held point `held_mm` lies (m): none, or
        more than the peg's length, is the flange."""
        return self.length if held_mm is None else min(held_mm * 1e-3, self.length)

    def set_held_reference(self, xy, held_m: float, tip_z: float, orn) -> None:
        """The reference of the point `held_m` up the peg's axis from its tip: at `xy`, with the
        orientation `orn`, at the height that puts the tip's reference at `tip_z`."""
        r = self.client.getMatrixFromQuaternion(orn)
        ax, ay, az = r[2], r[5], r[8]  # the peg's axis, tip-wards
        up = self.length - held_m  # from the held point up to the flange
        self.arm.set_reference(
            np.array([xy[0] - up * ax, xy[1] - up * ay, tip_z - self.length * az]), orn
        )

    def tip(self) -> np.ndarray:
        pos, q = self.client.getBasePositionAndOrientation(self.peg)
        axis = np.array(self.client.getMatrixFromQuaternion(q)).reshape(3, 3)[:, 2]
        return np.array(pos) + axis * (self.length / 2)

    def evaluate(self) -> dict:
        """Ground truth, the one definition of success: the tip at least `success_depth_m`
        below the board's top face and inside the hole's circle (a peg flung past the board's
        edge can be as low)."""
        tip = self.tip()
        off = np.hypot(tip[0] - self.hole_xy[0], tip[1] - self.hole_xy[1])
        depth = self.top_z - tip[2]
        return {
            "success": bool(depth >= self.success_depth and off < self.hole_radius),
            "depth_m": float(depth),
            "offset_m": float(off),
        }

    def depth(self) -> float:
        """How far the tip is below the board's top face (m); negative above it."""
        return self.top_z - self.tip()[2]

    def tare(self, steps: int) -> None:
        """Zero the wrist sensor as a real one is before contact: the mean reading over `steps`
        physics steps with the peg hanging in free space (its weight, and the sensor's bias)
        becomes the offset every later reading is taken from."""
        self.tare_offset = np.zeros(6)
        self._clean()  # what has been summed so far belongs to before the tare
        self.advance(steps)
        bias = self.sensor.bias if self.sensor is not None else 0.0
        self.tare_offset = self._clean() + bias

    def wrench(self) -> np.ndarray:
        """The load the peg puts on the flange, as a wrist F/T sensor between flange and holder
        reads it, in the base frame: force (N; at rest −m·g along z, the weight included) and
        torque about the flange (N·m). Bullet gives the weld's force in the world frame but its
        torque in the peg's frame about the peg's centre of mass: both are brought to the base
        frame and the flange here. With a `sensor`, the reading is the mean over the physics
        steps since the previous one (the sensor's anti-alias filter), plus its bias and noise;
        the pose is the current one (it changes by micrometres within a sample). After a
        `tare`, the reading taken then is subtracted first, as a zeroed sensor reads."""
        out = self._clean() - self.tare_offset
        if self.sensor is not None:
            return self.sensor.corrupt(out, self.sensor_rng)
        return out

    def _clean(self) -> np.ndarray:
        """The weld's wrench since the last reading (its mean over the steps), base frame,
        torque about the flange: no offset, bias or noise."""
        c = self.client
        if self._count:
            raw = [v / self._count for v in self._sum]
            self._sum, self._count = [0.0] * 6, 0
        else:
            raw = c.getConstraintState(self.weld)
        pos, q = c.getBasePositionAndOrientation(self.peg)
        rot = np.array(c.getMatrixFromQuaternion(q)).reshape(3, 3)
        fx, fy, fz = raw[:3]
        lx, ly, lz = np.array(pos) - self.arm.flange_pose()[0]  # flange → peg centre of mass
        out = np.empty(6)
        out[:3] = raw[:3]
        out[3:] = rot @ np.array(raw[3:])
        out[3] += ly * fz - lz * fy  # + lever × force
        out[4] += lz * fx - lx * fz
        out[5] += lx * fy - ly * fx
        return out

    def step(self) -> None:
        self.advance(1)

    def advance(self, steps: int) -> None:
        """`steps` physics steps, the law run at each, the reference and any external torque
        on the holder held (Bullet clears external loads after each step)."""
        arm_step, sim_step = self.arm.step, self.client.stepSimulation
        torque = self.holder_torque
        apply = self.client.applyExternalTorque
        read, weld, acc = self.client.getConstraintState, self.weld, self._sum
        for _ in range(steps):
            arm_step()
            if torque is not None:
                apply(self.peg, -1, torque, self.client.WORLD_FRAME)
            sim_step()
            r = read(weld)
            acc[0] += r[0]
            acc[1] += r[1]
            acc[2] += r[2]
            acc[3] += r[3]
            acc[4] += r[4]
            acc[5] += r[5]
        self._count += steps
        self.steps += steps
