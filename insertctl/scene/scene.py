"""The insertion scene: board with hole, object, hand, robot and wrist F/T sensor.

Task description: insert the held object into the hole of a board whose top face is the
plane z = 0 of the hole frame (the world frame here).
Randomizations: the object's planar position and yaw relative to the hole, and its in-grasp
roll/pitch (recipe `uncertainty`), drawn from the episode's generator.
Success conditions: `evaluate()` — the object's bottom below the surface by
`episode.insertion_depth_mm`, its footprint inside the hole outline (ground truth).

Geometry (outlines, convex pieces) is computed once per worker. Each `reset` instantiates a
fresh Bullet world from it: Bullet keeps contact caches across steps, and a fresh world makes
an episode's numbers depend only on its seed, not on which episodes ran before in that worker.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely import affinity

from insertctl import parts
from insertctl.objects.spec import ObjectSpec
from insertctl.recipe.loader import typed
from insertctl.recipe.schema import Recipe
from insertctl.scene.body import ObjectGeometry, create_object_body
from insertctl.scene.client import BulletClient, held_output
from insertctl.scene.ft_sensor import FTSensor, to_sensor_frame
from insertctl.scene.hole import HoleGeometry, create_board
from insertctl.units import GRAVITY, deg_to_rad, mm_to_m

_ORIGIN = (0.0, 0.0, 0.0)


BULLET_CONTACT_THRESHOLD_MM = 20.0  # Bullet's gContactBreakingThreshold
SOLVER_TYPES = {
    "sequential_impulse": "CONSTRAINT_SOLVER_LCP_SI",
    "dantzig": "CONSTRAINT_SOLVER_LCP_DANTZIG",
}
SOLVER_BANNERS = ("PyBullet: Constraint Solver", "switched solver")


def configure_physics(client, physics, timestep_s: float) -> None:
    """The recipe's Bullet settings (gravity, step, solver and its iterations, friction cone,
    constraint force mixing, contact ERP and threshold). The contact threshold is a
    process-wide Bullet global, shared by every client of a process: it is set every time, to
    the recipe's value or Bullet's default, so that an episode never inherits another
    recipe's. The solver and the constraint force mixing belong to the world (resetSimulation
    puts both back to Bullet's sequential impulse and 0) and are set every time too, so a
    world configured twice has the later recipe's."""
    threshold_mm = physics.contact_threshold_mm or BULLET_CONTACT_THRESHOLD_MM
    client.setGravity(0, 0, -GRAVITY)
    client.setTimeStep(timestep_s)
    client.setPhysicsEngineParameter(
        numSolverIterations=physics.solver_iterations,
        deterministicOverlappingPairs=1,
        contactBreakingThreshold=threshold_mm * 1e-3,
        enableConeFriction=int(physics.cone_friction),
        globalCFM=physics.global_cfm or 0.0,
    )
    if physics.contact_erp is not None:  # Bullet's own default stays where unset
        client.setPhysicsEngineParameter(contactERP=physics.contact_erp)
    # resetSimulation puts Bullet back on sequential impulse; a switch prints to stdout
    with held_output(1, drop=SOLVER_BANNERS):
        client.setPhysicsEngineParameter(
            constraintSolverType=getattr(client, SOLVER_TYPES[physics.solver])
        )


class InvalidEpisode(Exception):
    """NaN or exploding state: the episode is recorded as invalid with this reason."""


class InsertionScene:
    def __init__(self, recipe: Recipe, objects: dict[str, ObjectSpec], gui: bool = False) -> None:
        self.recipe = typed(recipe)
        sc = recipe.scene
        self.geometry = {
            name: ObjectGeometry.from_spec(spec, sc.curve_segments)
            for name, spec in objects.items()
        }
        self.holes = {
            name: HoleGeometry.for_shape(
                g.spec.shape,
                mm_to_m(sc.hole.clearance_for(g.spec)),
                mm_to_m(sc.hole.board_size_mm),
                mm_to_m(sc.hole.thickness_mm),
                sc.hole.construction,
                sc.hole.ring_boxes,
            )
            for name, g in self.geometry.items()
        }
        self.hand = parts.HANDS.get(sc.hand.name).load()(sc.hand.params)
        self.robot = parts.ROBOTS.get(sc.robot.name).load()(sc.robot.params)
        self.sensor = FTSensor(sc.ft_sensor)
        self.dt = recipe.physics.timestep_s
        self.sample_dt = 1.0 / sc.ft_sensor.rate_hz
        self._steps_per_sample = self.sample_dt / self.dt
        # per-step constraint readings of one sample, reused (pybullet returns tuples)
        self._wrench: list[tuple] = [()] * (int(math.ceil(self._steps_per_sample)) + 1)
        self.client = BulletClient(gui=gui)

        self.object_name: str | None = None

    # ---- episode set-up -------------------------------------------------------------
    def reset(
        self,
        object_name: str,
        error: np.ndarray,
        rng: np.random.Generator,
        hole: str | None = None,
    ) -> None:
        """error = (x_m, y_m, yaw_rad, roll_rad, pitch_rad) of the object relative to the hole;
        the hole is the object's own, or that of the scene's object `hole` (a curriculum's
        cylinder in a square hole)."""
        c = self.client
        c.resetSimulation()
        configure_physics(c, self.recipe.physics, self.dt)
        self.rng = rng
        self.object_name = object_name
        geom = self.geometry[object_name]
        self.geom = geom
        self.hand.set_object(geom.height)
        self.hole = self.holes[hole or object_name]
        hole_cfg = self.recipe.scene.hole
        depth = mm_to_m(hole_cfg.depth_mm) if hole_cfg.depth_mm is not None else None
        self.board = create_board(c, self.hole, hole_cfg.friction, depth)
        x, y, yaw, roll, pitch = (float(v) for v in error)
        self.hover_z = mm_to_m(self.recipe.episode.hover_height_mm)
        flange_pos = [x, y, self.hover_z + geom.height + self.hand.flange_to_grasp]
        flange_orn = c.getQuaternionFromEuler([0, 0, yaw])
        palm = self.hand.build(c, flange_pos, flange_orn)
        tilt = c.getQuaternionFromEuler([roll, pitch, 0])
        in_grasp = c.rotateVector(tilt, [0, 0, -geom.height])
        obj_pos, obj_orn = c.multiplyTransforms(
            flange_pos, flange_orn, [0, 0, -self.hand.flange_to_grasp], [0, 0, 0, 1]
        )
        obj_pos, obj_orn = c.multiplyTransforms(obj_pos, obj_orn, in_grasp, tilt)
        self.obj = create_object_body(c, geom, obj_pos, obj_orn)
        self._obj_com = list(c.getDynamicsInfo(self.obj, -1)[3])
        self.hand.grasp(c, self.obj, self._obj_com, in_grasp, tilt)
        self.robot.attach(c, palm, self.hand.flange_in_palm, flange_pos, flange_orn)
        self.palm = palm
        self.weight_n = GRAVITY * (self.hand.mass + geom.mass)
        self._compensation = [0.0, 0.0, self.weight_n]
        self._link_compensation = self._in_palm_frame(self._compensation, flange_orn)
        self.target_pos, self.target_orn = list(flange_pos), list(flange_orn)
        self.force_limit = self.robot.params.free_space_force_n
        self._actuate = self.hand.actuate if self.hand.actuated else None
        self._grasped = self.in_grasp()  # where the grasp puts the object
        self.hand.close(self)
        # a grasp that never held (a tilted object the fingers did not close around) is lost
        # here, not at the first sample, a second of free fall later
        if lost := self.dropped(" as the fingers closed on it"):
            raise InvalidEpisode(lost)
        self.time_s = 0.0
        self._tick_index = 0
        self._step_index = 0

    # ---- stepping ---------------------------------------------------------------------
    def command(
        self, pos, yaw: float | None = None, max_force: float | None = None, orn=None
    ) -> None:
        """The wrist's target: position, and yaw (or a whole orientation `orn`, a quaternion)."""
        self.target_pos = list(pos)
        if yaw is not None:
            self.target_orn = list(self.client.getQuaternionFromEuler([0, 0, yaw]))
        elif orn is not None:
            self.target_orn = list(orn)
        if max_force is not None:
            self.force_limit = max_force
        self.robot.command(self.target_pos, self.target_orn, self.force_limit)

    def tick(self) -> np.ndarray:
        """Advance one F/T sample period; return the sample (6,), sensor frame."""
        c = self.client
        self._tick_index += 1
        end = int(math.floor(self._tick_index * self._steps_per_sample + 1e-9))
        n = end - self._step_index
        buf = self._wrench
        step, state, cid = c.stepSimulation, c.getConstraintState, self.robot.constraint
        push, palm, frame = c.applyExternalForce, self.palm, c.LINK_FRAME
        # Payload compensation: the arm carries hand + object weight, so the wrist's force
        # limit acts on contact forces alone. Bullet clears external forces every step; the
        # palm's orientation is refreshed once per sample (it only yaws between samples).
        comp = self._link_compensation
        actuate = self._actuate
        if actuate is None:
            for i in range(n):
                push(palm, -1, comp, _ORIGIN, frame)
                step()
                buf[i] = state(cid)
        else:
            for i in range(n):
                push(palm, -1, comp, _ORIGIN, frame)
                actuate(c)
                step()
                buf[i] = state(cid)
        self._step_index = end
        self.time_s = end * self.dt
        lin = c.getBaseVelocity(self.obj)[0]
        speed = math.sqrt(lin[0] ** 2 + lin[1] ** 2 + lin[2] ** 2)
        if not speed <= self.recipe.physics.max_speed_m_s:  # also catches NaN
            if speed == speed and (dropped := self.dropped()):
                raise InvalidEpisode(dropped)  # falling out of the hand, not exploding
            raise InvalidEpisode(
                f"object speed {speed:.3g} m/s past physics.max_speed_m_s"
                if speed == speed
                else "NaN state"
            )
        # 2-3 rows: plain Python sums beat numpy's per-call overhead here
        mean = [sum(col) / n for col in zip(*buf[:n], strict=True)]
        mean[2] += self.weight_n  # the compensation is part of what the arm exerts
        orn = c.getBasePositionAndOrientation(self.palm)[1]
        self._link_compensation = self._in_palm_frame(self._compensation, orn)
        return self.sensor.corrupt(to_sensor_frame(c, mean, orn), self.rng)

    def step_hand(self) -> None:
        """One physics step outside the sampled clock (a hand's grasp before the episode):
        payload compensation and the hand's actuation as in `tick`, nothing recorded."""
        c = self.client
        c.applyExternalForce(self.palm, -1, self._link_compensation, _ORIGIN, c.LINK_FRAME)
        if self._actuate is not None:
            self._actuate(c)
        c.stepSimulation()

    def _in_palm_frame(self, vector, palm_orn):
        """A world vector in the palm's frame (external forces are applied in LINK_FRAME)."""
        c = self.client
        return c.rotateVector(c.invertTransform(_ORIGIN, palm_orn)[1], vector)

    # ---- state --------------------------------------------------------------------------
    def flange(self) -> tuple[np.ndarray, float]:
        """Commanded flange position and yaw (what the arm controller knows)."""
        yaw = self.client.getEulerFromQuaternion(self.target_orn)[2]
        return np.array(self.target_pos), yaw

    def wrist(self, palm: tuple | None = None) -> np.ndarray:
        """Where the flange is (the palm's pose carrying it, read now or given as `palm`),
        not where it is commanded."""
        c = self.client
        pos, orn = palm if palm is not None else c.getBasePositionAndOrientation(self.palm)
        return np.array(c.multiplyTransforms(pos, orn, self.hand.flange_in_palm, [0, 0, 0, 1])[0])

    def object_pose(self) -> tuple[tuple, tuple]:
        c = self.client
        com, orn = c.getBasePositionAndOrientation(self.obj)
        origin = c.multiplyTransforms(com, orn, [-v for v in self._obj_com], [0, 0, 0, 1])[0]
        return origin, orn

    def error(self) -> np.ndarray:
        """Ground-truth object error in the hole frame: (x, y, z, roll, pitch, yaw), m and rad."""
        pos, orn = self.object_pose()
        return np.array([*pos, *self.client.getEulerFromQuaternion(orn)])

    def truth(self) -> dict:
        """Ground truth of the compliant-hand paper's state: planar error e = (x, y, theta)
        and tilt (alpha, gamma), m and rad."""
        x, y, _, roll, pitch, yaw = self.error()
        return {"error": (float(x), float(y), float(yaw)), "tilt": (float(roll), float(pitch))}

    def in_grasp(self) -> tuple[float, ...]:
        """The object's frame in the palm's grasp frame (palm underside centre, palm axes):
        (x, y, z, roll, pitch, yaw), m and rad. For a rigid holder it stays where the grasp
        put it; in a compliant hand contact moves it."""
        c = self.client
        palm_pos, palm_orn = c.getBasePositionAndOrientation(self.palm)
        grasp = c.multiplyTransforms(
            palm_pos,
            palm_orn,
            [0, 0, -self.hand.flange_to_grasp + self.hand.flange_in_palm[2]],
            [0, 0, 0, 1],
        )
        inv = c.invertTransform(*grasp)
        pos, orn = c.multiplyTransforms(*inv, *self.object_pose())
        return (*pos, *c.getEulerFromQuaternion(orn))

    @property
    def steps(self) -> int:
        """Physics steps since the reset."""
        return self._step_index

    @property
    def compensation(self) -> tuple[float, ...]:
        """The payload-compensation force pushed on the palm before each step of the coming
        sample (palm frame)."""
        return tuple(self._link_compensation)

    def pushed_up(self) -> float:
        """How far contact has pushed the object up into the hand since the grasp put it (m;
        0 under 0.1 mm, a rigid holder's rounding): an underactuated finger curls under an
        upward load, so a short object grasped below the palm climbs towards it press by
        press. A real hand's joint encoders tell as much; the push-down's floor and the arm
        tilts' pivot follow it, so that the object still reaches the surface."""
        up = self.in_grasp()[2] - self._grasped[2]
        return up if up > 1e-4 else 0.0

    def dropped(self, when: str = "") -> str:
        """Why the hand no longer holds the object ('' while it does): it has fallen below, or
        moved sideways from, where the grasp put it by more than the hand's `drop_mm` (in the
        palm frame). Sliding up into the hand is not a drop: the palm stops it. `when` says
        when, in the reason."""
        limit = self.hand.drop_distance
        if limit is None:
            return ""
        now, then = self.in_grasp(), self._grasped
        down = then[2] - now[2]
        side = math.hypot(now[0] - then[0], now[1] - then[1])
        if down > limit or side > limit:
            what = f"{down * 1e3:.0f} mm down" if down > limit else f"{side * 1e3:.0f} mm sideways"
            return (
                f"dropped: the object moved {what} in the grasp{when} (limit {limit * 1e3:.0f} mm)"
            )
        return ""

    def evaluate(self) -> dict:
        """The one definition of success, used by episodes and tables alike."""
        pos, orn = self.object_pose()
        depth = -pos[2]
        yaw = self.client.getEulerFromQuaternion(orn)[2]
        foot = affinity.translate(
            affinity.rotate(self.geom.outline, yaw, origin=(0, 0), use_radians=True), pos[0], pos[1]
        )
        inside = bool(shapely.buffer(self.hole.outline, 1e-3).contains(foot))
        planar = math.hypot(pos[0], pos[1])
        ep = self.recipe.episode
        return {
            "success": bool(inside and depth >= mm_to_m(ep.insertion_depth_mm)),
            "depth_m": depth,
            "inside_outline": inside,
            "drifted": bool(
                planar > mm_to_m(ep.max_drift_mm) or abs(yaw) > deg_to_rad(ep.max_drift_deg)
            ),
        }

    # ---- motions between glances -----------------------------------------------------------
    def move_to(self, pos, yaw: float, speed_m_s: float | None = None) -> None:
        """Straight-line Cartesian move in free space at the robot's move speed, from where the
        wrist is. A glance ends pressing with its target below the surface (held back by the
        push-down's force limit); a move from that target would first press with the
        free-space force limit until the target had risen to the wrist."""
        speed = speed_m_s or mm_to_m(self.robot.params.move_speed_mm_s)
        yaw0 = self.flange()[1]
        start = self.wrist()
        goal = np.asarray(pos, dtype=float)
        dist = float(np.linalg.norm(goal - start))
        n = max(1, int(math.ceil(dist / (speed * self.sample_dt))))
        free = self.robot.params.free_space_force_n
        for k in range(1, n + 1):
            a = k / n
            self.command(start + a * (goal - start), yaw0 + a * (yaw - yaw0), free)
            self.tick()
        self._settle(goal, yaw)

    def _settle(self, goal: np.ndarray, yaw: float) -> None:
        """Hold the move's goal until the wrist is there (robot `settle_mm`, `settle_deg`),
        at most `settle_max_s`; nothing where `settle_mm` is null."""
        p = self.robot.params
        if getattr(p, "settle_mm", None) is None:
            return
        near_m, near_rad = mm_to_m(p.settle_mm), math.radians(p.settle_deg)
        c = self.client
        for _ in range(int(math.ceil(p.settle_max_s / self.sample_dt))):
            palm = c.getBasePositionAndOrientation(self.palm)  # one read for both tests
            turn = abs((c.getEulerFromQuaternion(palm[1])[2] - yaw + math.pi) % (2 * math.pi) - math.pi)  # fmt: skip
            if np.linalg.norm(goal - self.wrist(palm)) <= near_m and turn <= near_rad:
                return
            self.tick()

    def hover_height(self) -> float:
        return self.hover_z + self.geom.height + self.hand.flange_to_grasp

    def close(self) -> None:
        self.client.close()

    def __enter__(self) -> InsertionScene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
