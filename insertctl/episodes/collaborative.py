"""Continuous-control episodes of the collaborative paper (Sec. V), on `PegOnArm`:

- `demonstration`: the reference orientation is the hole's perturbed by a rotation about x
  and y (uniform random in collect, V-B); the robot prepares (spiral search, V-A), then its stiffness
  drops and a simulated teacher turns the peg towards the hole axis while the robot keeps
  pushing gently. The wrench φ and the peg's angular velocity ω are recorded at 100 Hz.
- `insertion`: after the same preparation, the reference orientation turns with ω̂ from a
  scheme (A–E, `insertctl.controller.orientation`) at 100 Hz until the peg is fully in or the
  trial's time is up (V-C).

The teacher stands for the human of Fig. 1: a proportional-integral corrective torque on the
end-effector towards the hole axis, computed from what it saw `delay_s` ago (reaction time),
with Gaussian noise and a torque limit (the integral stops growing at the limit); its
parameters are the collect policy's (`teacher`). By default the torque acts on the flange,
above the wrist sensor, as the paper's teacher grasps the robot (Fig. 1): the sensor reads the
contact alone; `teacher_grip: holder` puts it below the sensor instead. The sensor is zeroed
with the peg hanging in free space after the settle (`tare_sensor`), as a real one is.

`Collaborative` is the registered episode kind: collect plays demonstrations, eval plays
insertions, each episode's samples at the control rate are its rows.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from insertctl.controller.orientation import rotate_by
from insertctl.controller.params import TeacherParams
from insertctl.controller.spiral import SpiralSearch
from insertctl.episodes.kind import EpisodeKind, build_controllers
from insertctl.episodes.params import CollaborativeParams

HOLE_AXIS = np.array([0.0, 0.0, -1.0])  # the peg's axis points down, tip first


def peg_axis(scene) -> np.ndarray:
    q = scene.client.getBasePositionAndOrientation(scene.peg)[1]
    return np.array(scene.client.getMatrixFromQuaternion(q))[[2, 5, 8]]


def tip_and_axis(scene) -> tuple[np.ndarray, np.ndarray]:
    """The peg's tip (as `scene.tip()`) and axis from one read of its pose."""
    pos, q = scene.client.getBasePositionAndOrientation(scene.peg)
    axis = np.array(scene.client.getMatrixFromQuaternion(q))[[2, 5, 8]]
    return np.array(pos) + axis * (scene.length / 2), axis


def axis_error(axis: np.ndarray) -> np.ndarray:
    """The rotation vector that turns the peg's axis onto the hole's."""
    a, b = axis, HOLE_AXIS  # np.cross's own products, without its generality's cost per step
    cross = np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )
    s = float(np.linalg.norm(cross))
    angle = math.atan2(s, float(axis @ HOLE_AXIS))
    return cross * (angle / s) if s > 1e-12 else np.zeros(3)


def tilt_deg(scene) -> float:
    """The angle between the peg's axis and the hole's (ground truth)."""
    return math.degrees(float(np.linalg.norm(axis_error(peg_axis(scene)))))


def perturbed_by(scene, ax: float, ay: float) -> tuple:
    """R_r = R_f R_h: the hole's orientation turned by ax about x and ay about y (rad)."""
    c = scene.client
    turn = c.getQuaternionFromEuler([float(ax), float(ay), 0.0])
    return c.multiplyTransforms([0, 0, 0], turn, [0, 0, 0], scene.down)[1]


@dataclass(frozen=True)
class Rates:
    """The physics step and how many of them make one control step."""

    dt: float
    per_control: int

    @property
    def control_dt(self) -> float:
        return self.dt * self.per_control

    @classmethod
    def of(cls, timestep_s: float, control_hz: float) -> Rates:
        per = round(1.0 / (timestep_s * control_hz))
        if per < 1 or abs(per * timestep_s * control_hz - 1.0) > 1e-6:
            raise ValueError(
                "kind.params.control_hz: the physics rate (1 / physics.timestep_s) must be a whole multiple of it"
            )
        return cls(timestep_s, per)


def prepare(scene, orn, p: CollaborativeParams, rates: Rates) -> bool:
    """Settle above the start with the given reference orientation, then V-A's search, its
    reference updated at the control rate."""
    start = _settle(scene, orn, scene.start_xy, p, rates)
    search = SpiralSearch(p.spiral, start, scene.arm.params.stiffness_n_m)
    t, dt_control = 0.0, rates.control_dt
    while search.phase not in ("found", "timeout", "no_contact"):
        scene.set_tip_reference(search.reference(t, scene.wrench(), lowest_point(scene)[2]), orn)
        scene.advance(rates.per_control)
        t += dt_control
    # a peg right over a wide hole drops in on the way down, with no transient to feel
    scene.found = search.phase == "found" or scene.depth() * 1e3 > p.start_height_mm
    scene.found_in_hole = scene.found and end_face_in_hole(scene)
    return scene.found


def _face_frame(axis: np.ndarray):
    """Two unit vectors spanning the end face's plane of a peg of this axis."""
    e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


def _face_points(scene, disc: np.ndarray) -> np.ndarray:
    """Points of the peg's end face as Bullet collides it: a cylinder primitive is its core,
    shrunk by its collision margin m, swept by a sphere of radius m (its edges rounded by m);
    each point of the core's end face `disc` (unit-disc coordinates), m below it."""
    tip, axis = tip_and_axis(scene)
    e1, e2 = _face_frame(axis)
    m, core = scene.peg_margin, scene.radius - scene.peg_margin
    centre = tip - m * axis
    return centre + core * (disc[:, :1] * e1 + disc[:, 1:] * e2) - np.array([0.0, 0.0, m])


def lowest_point(scene) -> np.ndarray:
    """The lowest point of the peg's end face (on its rounded rim when tilted), from its pose."""
    tip, axis = tip_and_axis(scene)
    side = np.array([axis[2] * axis[0], axis[2] * axis[1], axis[2] * axis[2] - 1.0])
    n = float(np.linalg.norm(side))  # side: straight down, less its part along the axis
    m, core = scene.peg_margin, scene.radius - scene.peg_margin
    rim = side * (core / n) if n > 1e-9 else 0.0
    return tip - m * axis + rim - np.array([0.0, 0.0, m])


_ANGLES = np.linspace(0.0, 2 * math.pi, 72, endpoint=False)
_DISC = np.concatenate(  # points of a unit disc: its centre, and rings out to the rim
    [np.zeros((1, 2))]
    + [f * np.stack([np.cos(_ANGLES), np.sin(_ANGLES)], axis=1) for f in (0.25, 0.5, 0.75, 1.0)]
)


FOUND_DEPTH_M = 1e-4  # deeper than the contact's own sinking into the board (µm here)


def end_face_in_hole(scene) -> bool:
    """Ground truth of "found" (Fig. 4, right: some part of the peg has fallen into the hole):
    some point of the peg's end face (sampled on rings, 5° apart on the rim, as Bullet
    collides it: `_face_points`) is inside the hole's circle and more than `FOUND_DEPTH_M`
    below the board's top (a face resting on the board sinks micrometres into it, and over
    the hole's edge its points are then below the top too)."""
    points = _face_points(scene, _DISC)
    off = np.hypot(points[:, 0] - scene.hole_xy[0], points[:, 1] - scene.hole_xy[1])
    below = points[:, 2] < scene.top_z - FOUND_DEPTH_M
    return bool(np.any(below & (off < scene.hole_radius)))


def held_xy(scene, p: CollaborativeParams) -> np.ndarray:
    """The x-y the controller maintains after the search: where the held point (`held_mm`
    up the peg's axis from its tip) is now."""
    tip, axis = tip_and_axis(scene)
    return (tip - scene.held_m(p.held_mm) * axis)[:2].copy()


def _push_reference(scene, orn, ref_xy, k_trans: float, push_n: float, held_mm) -> None:
    """The held point's reference at `ref_xy`, the reference orientation `orn`, and the tip's
    reference push/k below the tip: a gentle constant push."""
    scene.set_held_reference(ref_xy, scene.held_m(held_mm), scene.tip()[2] - push_n / k_trans, orn)


class Teacher:
    def __init__(self, t: TeacherParams, dt: float, rng: np.random.Generator) -> None:
        self.t, self.dt, self.rng = t, dt, rng
        self.seen: deque[np.ndarray] = deque()
        self.delay_steps = max(0, round(t.delay_s / dt))
        self.integral = np.zeros(3)

    def torque(self, axis: np.ndarray) -> np.ndarray:
        t = self.t
        self.seen.append(axis_error(axis))
        err = self.seen.popleft() if len(self.seen) > self.delay_steps else np.zeros(3)
        out = t.gain_nm_rad * err + t.integral_nm_rad_s * self.integral
        norm = float(np.linalg.norm(out))
        if norm < t.limit_nm:
            self.integral += err * self.dt
        else:
            out *= t.limit_nm / norm
        return out + self.rng.normal(0.0, t.noise_nm, size=3)


def _sense(scene) -> tuple[np.ndarray, np.ndarray]:
    """(φ: the wrist wrench, base frame; ω: the peg's angular velocity, base frame)."""
    return scene.wrench(), np.array(scene.client.getBaseVelocity(scene.peg)[1])


def demonstration(
    scene,
    orn,
    teacher: TeacherParams,
    rng: np.random.Generator,
    p: CollaborativeParams,
    rates: Rates,
) -> Outcome:
    """V-B: prepare, then lower the stiffness and let the teacher guide the peg. Rows
    (t_s, φ ×6, ω ×3, e ×3) at the control rate, ω the peg's measured angular velocity, e the
    rotation that would put the peg on the hole's axis (ground truth); the teacher's torque and
    the reference change at the control rate too."""
    if not prepare(scene, orn, p, rates):
        return Outcome(False, False, p.trial_s, [])
    scene.arm.set_gains(p.demo_stiffness_n_m, p.demo_stiffness_nm_rad)
    ref_xy = held_xy(scene, p)
    guide = Teacher(teacher, rates.control_dt, rng)
    rows: list[list[float]] = []
    no_force = np.zeros(3)
    try:
        for k in range(int(round(p.trial_s / rates.control_dt))):
            torque = guide.torque(peg_axis(scene))
            if p.teacher_grip == "holder":
                scene.holder_torque = torque.tolist()
            else:
                scene.arm.external = (no_force, torque)
            _push_reference(scene, orn, ref_xy, p.demo_stiffness_n_m, p.push_force_n, p.held_mm)
            scene.advance(rates.per_control)
            phi, omega = _sense(scene)
            t = (k + 1) * rates.control_dt
            # sensed after the control step, with the axis error then (ground truth)
            rows.append([t, *phi, *omega, *axis_error(peg_axis(scene))])
            scene.check_speed()
            if scene.evaluate()["success"]:
                _check_aligned(scene, p)
                return Outcome(True, True, t, rows)
        return Outcome(True, False, p.trial_s, rows)
    finally:
        scene.arm.external = scene.holder_torque = None


def _check_aligned(scene, p: CollaborativeParams) -> None:
    # pybullet: not imported at validation
    from insertctl.scene.scene import InvalidEpisode

    tilt = tilt_deg(scene)
    if tilt > p.aligned_deg:
        raise InvalidEpisode(
            f"peg {p.full_depth_mm:g} mm in but {tilt:.1f} deg off the hole axis: through the wall"
        )


@dataclass
class Outcome:
    found: bool  # the search found the hole
    inserted: bool
    time_s: float  # after the search, until fully in (the trial's time when not)
    rows: list[list[float]]  # (t_s, φ ×6, ω ×3, e ×3) at the control rate
    collapsed: bool = False  # ended early: the peg turned `collapse_deg` off the hole axis

    def norms(self) -> tuple[float, float]:
        """Mean norms of the contact force and torque over the rows."""
        if not self.rows:
            return math.nan, math.nan
        w = np.asarray(self.rows)[:, 1:7]
        return (
            float(np.linalg.norm(w[:, :3], axis=1).mean()),
            float(np.linalg.norm(w[:, 3:], axis=1).mean()),
        )


def insertion(scene, scheme, orn, rng: np.random.Generator, p: CollaborativeParams, rates: Rates):
    """V-C: prepare, then turn the reference orientation with the scheme's ω̂ at the control
    rate until the peg is fully in or the trial's time is up. Rows (t_s, φ ×6, ω̂ ×3, e ×3)."""
    if not prepare(scene, orn, p, rates):
        return Outcome(False, False, p.trial_s, [])
    return descend(scene, scheme, orn, rng, p, rates)


def settle_over(scene, orn, xy, p: CollaborativeParams, rates: Rates) -> None:
    """In place of the search (the capture bench): the tip settled `start_height_mm` above
    the board at `xy`, with the reference orientation `orn`, as if the search had found the
    hole there."""
    _settle(scene, orn, xy, p, rates)
    scene.found = True


def _settle(scene, orn, xy, p: CollaborativeParams, rates: Rates) -> np.ndarray:
    """The arm at its stiffness, the tip's reference `start_height_mm` above the board at
    `xy` with the orientation `orn`, held for `settle_s`; then the wrist sensor zeroed over
    one control period with the peg in free space (`tare_sensor`). Returns the reference."""
    k = scene.arm.params
    scene.arm.set_gains(k.stiffness_n_m, k.stiffness_nm_rad)
    start = np.array([*xy, scene.top_z + p.start_height_mm * 1e-3])
    scene.set_tip_reference(start, orn)
    scene.advance(int(round(p.settle_s / rates.dt)))
    if p.tare_sensor:
        scene.tare(rates.per_control)
    return start


def control_step(scene, orn, omega: np.ndarray, ref_xy, p: CollaborativeParams, rates: Rates):
    """One control period of V-C after the search: ω̂ bounded to `max_angular_speed_rad_s`,
    the reference orientation turned by it, the gentle push with the held point at `ref_xy`
    (`held_xy`), the physics steps.
    (the new reference orientation, ω̂ as applied)."""
    limit = p.max_angular_speed_rad_s
    speed = math.sqrt(float(omega @ omega))
    if speed > limit:
        omega = omega * (limit / speed)
    orn = rotate_by(orn, omega, rates.control_dt, scene.client)
    _push_reference(scene, orn, ref_xy, scene.arm.params.stiffness_n_m, p.push_force_n, p.held_mm)
    scene.advance(rates.per_control)
    scene.check_speed()
    return orn, omega


def verdict(scene, p: CollaborativeParams) -> str:
    """After a control period: `inserted` (fully in, and in along the axis), `collapsed` (the
    peg turned `collapse_deg` off the hole axis), or '' (go on)."""
    if scene.evaluate()["success"]:
        _check_aligned(scene, p)
        return "inserted"
    return "collapsed" if tilt_deg(scene) > p.collapse_deg else ""


def descend(scene, scheme, orn, rng: np.random.Generator, p: CollaborativeParams, rates: Rates):
    """V-C after the search: the gentle push with the held point kept at its x-y, the reference
    orientation turned by the scheme's ω̂, until fully in, collapsed or out of time."""
    ref_xy = held_xy(scene, p)
    dt_control = rates.control_dt
    rows: list[list[float]] = []
    for k in range(int(round(p.trial_s / dt_control))):
        phi = scene.wrench()
        error = axis_error(peg_axis(scene))  # ground truth, logged; the oracle's input alone
        omega = scheme(phi, rng, error if scheme.reads_truth else None)
        orn, omega = control_step(scene, orn, omega, ref_xy, p, rates)
        rows.append([k * dt_control, *phi, *omega, *error])
        ended = verdict(scene, p)
        if ended == "inserted":
            return Outcome(True, True, (k + 1) * dt_control, rows)
        if ended == "collapsed":
            return Outcome(True, False, p.trial_s, rows, collapsed=True)
    return Outcome(True, False, p.trial_s, rows)


# ---- the registered episode kind ------------------------------------------------------------
SAMPLE_COLUMNS = [
    "episode_id",
    "object_name",
    "controller",
    "step",
    "t_s",
    "f_x_n",
    "f_y_n",
    "f_z_n",
    "t_x_nm",
    "t_y_nm",
    "t_z_nm",
    "w_x_rad_s",  # collect: the peg's measured ω; eval: the scheme's ω̂
    "w_y_rad_s",
    "w_z_rad_s",
    # the rotation vector that would put the peg's axis on the hole's when φ was read (ground
    # truth, no scheme but the oracle reads it): how well ω̂ aims is cos(ω̂, e)
    "e_x_rad",
    "e_y_rad",
    "e_z_rad",
    "episode_success",  # the episode's outcome (a demonstration completed, a trial inserted)
]


def grid_tilt(trial: int, grid: tuple[int, int], range_deg: float) -> tuple[float, float]:
    """(about x, about y) in degrees of eval trial k: point k mod (nx·ny) of an equally
    spaced grid over [−range, range]² (one value, 0, where a side has one point)."""
    nx, ny = grid
    k = trial % (nx * ny)

    def at(i: int, n: int) -> float:
        return 0.0 if n == 1 else -range_deg + 2 * range_deg * i / (n - 1)

    return at(k // ny, nx), at(k % ny, ny)


class CollaborativeWorker:
    """One arm scene per object, built at first use and reset from its saved state."""

    def __init__(self, recipe, objects: dict, controllers: list, models: dict) -> None:
        self.recipe, self.objects = recipe, objects
        self.p: CollaborativeParams = recipe.kind.params
        self.rates = Rates.of(recipe.physics.timestep_s, self.p.control_hz)
        self.controllers = build_controllers(controllers, models)
        self.scenes: dict[str, tuple] = {}

    def scene_for(self, name: str):
        """The object's scene and its saved start state, built once per worker."""
        if name in self.scenes:
            return self.scenes[name]
        # pybullet: not imported at validation
        from insertctl.scene.arm_scene import PegOnArm
        from insertctl.scene.client import BulletClient
        from insertctl.scene.scene import configure_physics

        r, spec = self.recipe, self.objects[name]
        hole = r.scene.hole
        clearance_mm = hole.clearance_for(spec)
        client = BulletClient()
        try:
            configure_physics(client, r.physics, r.physics.timestep_s)
            scene = PegOnArm(
                client, r.scene.robot.params, diameter_m=spec.shape.diameter_mm * 1e-3,
                length_m=spec.height_mm * 1e-3, mass_kg=spec.mass_g * 1e-3,
                friction=spec.friction, clearance_m=clearance_mm * 1e-3,
                construction=hole.construction, ring_boxes=hole.ring_boxes, board_size_m=hole.board_size_mm * 1e-3,
                board_thickness_m=hole.thickness_mm * 1e-3, board_friction=hole.friction,
                max_speed_m_s=r.physics.max_speed_m_s, success_depth_m=r.kind.params.full_depth_mm * 1e-3,
                arm=r.scene.robot.name,
            )  # fmt: skip
            # pybullet: not imported at validation
            from insertctl.scene.ft_sensor import FTSensor

            scene.sensor = FTSensor(r.scene.ft_sensor)
            state = client.saveState()
        except BaseException:
            client.close()
            raise
        self.scenes[name] = (scene, state)
        return scene, state

    def start(self, task, tilt_deg=None):
        """The task's start: the object's scene reset, the hole placed off by the trial's
        offset, the sensor's noise seeded by the trial, the reference orientation tilted
        (collect: the trial's draw; eval: its grid point; `tilt_deg`, (about x, about y),
        in its place where given). (scene, reference orientation, hole offset in m, tilt in
        deg, the episode's own generator.)"""
        p = self.p
        scene, state = self.scene_for(task.object_name)
        scene.reset(state)
        init_rng, run_rng = task.rngs(self.recipe.seed)
        # the start depends on the trial alone, so that every scheme meets the same starts
        offset = init_rng.uniform(-1.0, 1.0, size=2) * p.hole_offset_mm * 1e-3
        if task.stage == "collect":
            tilt = init_rng.uniform(-p.perturbation_deg, p.perturbation_deg, size=2)
        else:
            tilt = np.array(grid_tilt(task.trial, p.eval_grid, p.eval_range_deg))
        if tilt_deg is not None:
            tilt = np.asarray(tilt_deg, dtype=float)
        scene.sensor_rng = np.random.default_rng(init_rng.integers(2**63))  # same for every scheme
        scene.place_hole(offset)
        return scene, perturbed_by(scene, *np.radians(tilt)), offset, tilt, run_rng

    def run(self, task) -> tuple[dict, list[dict]]:
        # pybullet: not imported at validation
        from insertctl.scene.scene import InvalidEpisode

        p, rates = self.p, self.rates
        scene, orn, offset, tilt, run_rng = self.start(task)
        name, policy = self.controllers[task.controller_index]
        reason = ""
        try:
            if task.stage == "collect":
                out = demonstration(scene, orn, policy, run_rng, p, rates)
            else:
                out = insertion(scene, policy, orn, run_rng, p, rates)
        except InvalidEpisode as exc:
            out, reason = Outcome(scene.found, False, p.trial_s, []), str(exc)
        force, torque = out.norms()
        tilt_left = tilt_deg(scene)
        record = task.record(name) | {
            "init_tilt_x_deg": float(tilt[0]),
            "init_tilt_y_deg": float(tilt[1]),
            "hole_dx_mm": float(offset[0] * 1e3),
            "hole_dy_mm": float(offset[1] * 1e3),
            "found": out.found,
            # the search said found but no part of the end face is in the hole
            "false_find": bool(out.found and not scene.found_in_hole),
            "success": out.inserted and not reason,
            "collapsed": out.collapsed,
            "invalid": bool(reason),
            "invalid_reason": reason,
            "time_s": out.time_s,
            "depth_mm": float(scene.depth() * 1e3),
            "final_tilt_deg": tilt_left,
            "force_norm_n": force,
            "torque_norm_nm": torque,
            "sim_time_s": scene.time_s,
        }
        rows = [
            {
                "episode_id": task.episode_id,
                "object_name": task.object_name,
                "controller": name,
                "step": i,
                **dict(zip(SAMPLE_COLUMNS[4:-1], row, strict=True)),
                "episode_success": record["success"],
            }
            for i, row in enumerate(out.rows)
        ]
        return record, rows

    def close(self) -> None:
        for scene, _ in self.scenes.values():
            scene.client.close()
        self.scenes.clear()


class Collaborative(EpisodeKind):
    name = "collaborative"
    replayable = True  # `insertctl show`, through ImpedanceInsertion-v0
    # the peg is welded to the arm's flange: no hand holds it
    unused = ("uncertainty", "episode", "glance", "scene.hand", "scene.tactile")
    rows = "samples"
    columns = SAMPLE_COLUMNS
    row_order = ("episode_id", "step")
    shapes = ("cylinder",)

    worker_class = CollaborativeWorker
    report_target = "insertctl.report.collaborative:report"
    default_table = "collaborative"

    def problems(self, recipe, objects) -> list[str]:
        out = super().problems(recipe, objects)
        try:
            Rates.of(recipe.physics.timestep_s, recipe.kind.params.control_hz)
        except ValueError as exc:
            out.append(str(exc))
        if recipe.scene.ft_sensor.rate_hz != recipe.kind.params.control_hz:
            out.append(
                f"scene.ft_sensor.rate_hz: the collaborative kind samples the wrist sensor at kind.params.control_hz ({recipe.kind.params.control_hz:g})"
            )
        return out


COLLABORATIVE = Collaborative()
