"""Speed of insertctl's glance loop against a bare pybullet script doing the same physics.

What is measured, per object of the recipe (one core, pybullet DIRECT):

* ``insertctl``: `InsertionScene.reset` with a fixed error and seed, then `glances` times
  `VerticalPress.run` followed by a lift to hover height (`scene.move_to`). Only the glance
  and lift stepping is timed, not the reset.
* ``raw``: the same scene built with plain pybullet calls (geometry, masses and poses prepared
  by insertctl beforehand), then a replay of the constraint commands insertctl issued, tick by
  tick, with the per-step calls `InsertionScene.tick` makes (payload compensation force,
  `stepSimulation`, `getConstraintState`) and its per-tick reads (object velocity, palm
  orientation for the next compensation). The commands are recorded from one insertctl run, so
  both sides integrate bit-for-bit the same trajectory (checked: `replay_max_abs_diff_m`).
* ``floor`` (optional key): only the calls that change the physics — `changeConstraint`,
  `applyExternalForce` with the recorded compensation and `stepSimulation`.

Everything insertctl does beyond ``raw`` (F/T averaging and frame change, sensor noise, the
glance's bookkeeping, `move_to` interpolation) is its overhead: `ratio_vs_raw` is insertctl's
steps/s over raw's, on the same steps.

The sides are interleaved repetition by repetition, the order rotated each round, and each
side's best round per object is kept (`insertctl.bench.harness`). The headline
`realtime_factor` is the slowest object's: a table runs at its objects' mix, and the slowest
bounds it; every object's is in `per_object`.

    python -m insertctl.bench.glance_loop --out results/bench/glance_loop.json
"""

from __future__ import annotations

import gc
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from insertctl.bench.harness import Best, bench_main, interleaved, slowest
from insertctl.glance.vertical_press import VerticalPress
from insertctl.recipe.loader import load_recipe
from insertctl.scene.body import center_of_mass, piece_obj
from insertctl.scene.client import import_pybullet
from insertctl.scene.hole import BOARD_MARGIN_M
from insertctl.scene.scene import InsertionScene
from insertctl.scene.shapes import MESH_MARGIN_M
from insertctl.units import GRAVITY

pb = import_pybullet()  # quiet

# x, y (m), yaw, roll, pitch (rad): off the hole by more than the clearance, so every glance
# ends on the board surface and the lift brings the object back to the same hover pose.
ERROR = np.array([0.008, 0.004, 0.05, 0.0, 0.0])
SEED = 0
SIDES = ("raw", "insertctl", "floor")

Vec = tuple[float, ...]
Command = tuple[
    Vec, Vec, float
]  # changeConstraint: child pivot, child frame orientation, max force


@dataclass(frozen=True)
class Tick:
    """One F/T sample period as insertctl ran it."""

    commands: tuple[Command, ...]  # issued since the previous tick, in order
    steps: int
    compensation: Vec  # palm-frame payload force used during these steps (for the floor)


@dataclass(frozen=True)
class RawSpec:
    """Plain data for the bare-pybullet build: no insertctl object is needed to use it."""

    timestep: float
    solver_iterations: int
    board_vertices: list[list[float]]
    board_indices: list[int]
    board_friction: float
    palm_half_extents: list[float]
    palm_mass: float
    palm_pos: Vec
    flange_pos: Vec
    flange_orn: Vec
    obj_shape: dict[str, Any]  # createCollisionShapeArray keyword arguments
    obj_mass: float
    obj_pos: Vec
    obj_orn: Vec
    obj_com: list[float]  # inertial frame in the object frame
    obj_margin: float | None
    obj_friction: float
    grasp_pos: Vec  # object frame in the palm frame (both at their centres of mass)
    grasp_orn: Vec
    wrist_in_palm: list[float]
    free_force: float
    payload: list[float]  # world-frame compensation force
    script: tuple[Tick, ...]
    final_obj_pos: Vec  # where insertctl left the object


@dataclass
class RawWorld:
    client: int
    palm: int
    obj: int
    wrist: int


# ---- the insertctl side --------------------------------------------------------------------
def run_glances(scene: InsertionScene, glance: VerticalPress, glances: int) -> None:
    for _ in range(glances):
        glance.run(scene)
        pos, yaw = scene.flange()
        scene.move_to([pos[0], pos[1], scene.hover_height()], yaw)


def time_insertctl(
    scene: InsertionScene, name: str, glance: VerticalPress, glances: int
) -> tuple[float, int, Vec]:
    scene.reset(name, ERROR, np.random.default_rng(SEED))
    gc.collect()  # start each timed segment, on either side, from the same heap state
    k0 = scene.steps
    t0 = time.perf_counter()
    run_glances(scene, glance, glances)
    wall = time.perf_counter() - t0
    return wall, scene.steps - k0, scene.client.getBasePositionAndOrientation(scene.obj)[0]


def record_script(
    scene: InsertionScene, name: str, glance: VerticalPress, glances: int
) -> tuple[Tick, ...]:
    """Run the glances once with the wrist command and tick wrapped, to log what reached Bullet.

    Instance attributes shadow the methods, so VerticalPress and move_to go through the
    wrappers unchanged; they are removed afterwards and never timed.
    """
    scene.reset(name, ERROR, np.random.default_rng(SEED))
    robot = scene.robot
    real_command, real_tick = robot.command, scene.tick
    pending: list[Command] = []
    ticks: list[Tick] = []

    def command(pos, orn, max_force: float) -> None:
        pending.append((tuple(map(float, pos)), tuple(map(float, orn)), float(max_force)))
        real_command(pos, orn, max_force)

    def tick() -> np.ndarray:
        comp, k0 = scene.compensation, scene.steps
        sample = real_tick()
        ticks.append(Tick(tuple(pending), scene.steps - k0, comp))
        pending.clear()
        return sample

    robot.command, scene.tick = command, tick  # type: ignore[method-assign]
    try:
        run_glances(scene, glance, glances)
    finally:
        del robot.command, scene.tick
    return tuple(ticks)


# physics settings the bare build does not make (it keeps Bullet's defaults for them); the
# insertctl-side object speed check is not Bullet's
REPLAYED = ("timestep_s", "solver_iterations", "max_speed_m_s")


def _unreplayed_physics(physics) -> list[str]:
    defaults = type(physics)()
    return [
        k
        for k in type(physics).model_fields
        if k not in REPLAYED and getattr(physics, k) != getattr(defaults, k)
    ]


def raw_spec(scene: InsertionScene, name: str, glance: VerticalPress, glances: int) -> RawSpec:
    """Everything the bare build needs, read from insertctl right after a reset (same math as
    `InsertionScene.reset`, so the bare world starts bit-identical)."""
    unreplayed = _unreplayed_physics(scene.recipe.physics)
    if unreplayed:
        raise ValueError(
            f"the bare build sets Bullet's step and solver iterations only; the recipe also sets physics.{', physics.'.join(unreplayed)}"
        )
    script = record_script(scene, name, glance, glances)
    final = scene.client.getBasePositionAndOrientation(scene.obj)[0]
    scene.reset(name, ERROR, np.random.default_rng(SEED))
    c, geom, hand = scene.client, scene.geom, scene.hand
    flange_pos, flange_orn = tuple(scene.target_pos), tuple(scene.target_orn)
    _, _, _, roll, pitch = (float(v) for v in ERROR)
    tilt = c.getQuaternionFromEuler([roll, pitch, 0])
    in_grasp = c.rotateVector(tilt, [0, 0, -geom.height])
    obj_pos, obj_orn = c.multiplyTransforms(
        flange_pos, flange_orn, [0, 0, -hand.flange_to_grasp], [0, 0, 0, 1]
    )
    obj_pos, obj_orn = c.multiplyTransforms(obj_pos, obj_orn, in_grasp, tilt)
    grasp_pos, grasp_orn = c.multiplyTransforms(
        [0, 0, -hand.height / 2], [0, 0, 0, 1], in_grasp, tilt
    )
    parts = geom.parts
    kinds = {"box": pb.GEOM_BOX, "cylinder": pb.GEOM_CYLINDER, "mesh": pb.GEOM_MESH}
    shape = {
        "shapeTypes": [kinds[p.kind] for p in parts],
        "halfExtents": [[p.half_xy[0], p.half_xy[1], (p.z1 - p.z0) / 2] for p in parts],
        "radii": [p.radius for p in parts],
        "lengths": [p.z1 - p.z0 for p in parts],
        # the OBJ hulls reset wrote into the scene's mesh folder
        "fileNames": [str(piece_obj(p)) if p.kind == "mesh" else "" for p in parts],
        "meshScales": [[1, 1, 1]] * len(parts),
        "collisionFramePositions": [list(p.frame) for p in parts],
    }
    return RawSpec(
        timestep=scene.dt,
        solver_iterations=scene.recipe.physics.solver_iterations,
        board_vertices=[list(v) for v in scene.hole.vertices],
        board_indices=list(scene.hole.indices),
        board_friction=scene.recipe.scene.hole.friction,
        palm_half_extents=[hand.size / 2, hand.size / 2, hand.height / 2],
        palm_mass=hand.mass,
        palm_pos=tuple(
            c.multiplyTransforms(flange_pos, flange_orn, [0, 0, -hand.height / 2], [0, 0, 0, 1])[0]
        ),
        flange_pos=flange_pos,
        flange_orn=flange_orn,
        obj_shape=shape,
        obj_mass=geom.mass,
        obj_pos=tuple(obj_pos),
        obj_orn=tuple(obj_orn),
        obj_com=center_of_mass(geom.parts),
        obj_margin=MESH_MARGIN_M if any(p.kind == "mesh" for p in parts) else None,
        obj_friction=geom.spec.friction,
        grasp_pos=tuple(grasp_pos),
        grasp_orn=tuple(grasp_orn),
        wrist_in_palm=hand.flange_in_palm,
        free_force=scene.robot.params.free_space_force_n,
        payload=[0.0, 0.0, GRAVITY * (hand.mass + geom.mass)],
        script=script,
        final_obj_pos=tuple(final),
    )


# ---- the bare pybullet side ----------------------------------------------------------------
def raw_build(cid: int, s: RawSpec) -> RawWorld:
    """The scene of `InsertionScene.reset`, same calls in the same order, plain pybullet."""
    k = {"physicsClientId": cid}
    pb.resetSimulation(**k)
    pb.setGravity(0, 0, -GRAVITY, **k)
    pb.setTimeStep(s.timestep, **k)
    pb.setPhysicsEngineParameter(
        numSolverIterations=s.solver_iterations,
        deterministicOverlappingPairs=1,
        contactBreakingThreshold=0.02,  # Bullet's default, as configure_physics sets it
        **k,
    )
    board_shape = pb.createCollisionShape(
        pb.GEOM_MESH,
        vertices=s.board_vertices,
        indices=s.board_indices,
        flags=pb.GEOM_FORCE_CONCAVE_TRIMESH,
        **k,
    )
    board = pb.createMultiBody(baseMass=0, baseCollisionShapeIndex=board_shape, **k)
    pb.changeDynamics(
        board,
        -1,
        collisionMargin=BOARD_MARGIN_M,
        lateralFriction=s.board_friction,
        restitution=0.0,
        **k,
    )
    palm_shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=s.palm_half_extents, **k)
    palm = pb.createMultiBody(
        baseMass=s.palm_mass,
        baseCollisionShapeIndex=palm_shape,
        basePosition=s.palm_pos,
        baseOrientation=s.flange_orn,
        **k,
    )
    obj_shape = pb.createCollisionShapeArray(**s.obj_shape, **k)
    obj = pb.createMultiBody(
        baseMass=s.obj_mass,
        baseCollisionShapeIndex=obj_shape,
        basePosition=s.obj_pos,
        baseOrientation=s.obj_orn,
        baseInertialFramePosition=s.obj_com,
        **k,
    )
    if s.obj_margin is not None:
        pb.changeDynamics(obj, -1, collisionMargin=s.obj_margin, **k)
    pb.changeDynamics(obj, -1, lateralFriction=s.obj_friction, restitution=0.0, **k)
    pb.setCollisionFilterPair(palm, obj, -1, -1, 0, **k)
    grasp = pb.createConstraint(
        palm,
        -1,
        obj,
        -1,
        pb.JOINT_FIXED,
        [0, 0, 0],
        s.grasp_pos,
        [-v for v in s.obj_com],
        parentFrameOrientation=s.grasp_orn,
        **k,
    )
    pb.changeConstraint(grasp, maxForce=1e4, **k)
    wrist = pb.createConstraint(
        palm, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], s.wrist_in_palm, s.flange_pos, **k
    )
    pb.changeConstraint(
        wrist,
        jointChildPivot=s.flange_pos,
        jointChildFrameOrientation=s.flange_orn,
        maxForce=s.free_force,
        **k,
    )
    return RawWorld(cid, palm, obj, wrist)


def raw_replay(w: RawWorld, s: RawSpec) -> None:
    """What InsertionScene.tick asks of Bullet per step and per tick, with minimal Python."""
    cid, palm, obj, wrist = w.client, w.palm, w.obj, w.wrist
    change, push, step, state = (
        pb.changeConstraint,
        pb.applyExternalForce,
        pb.stepSimulation,
        pb.getConstraintState,
    )
    velocity, pose, rotate, invert = (
        pb.getBaseVelocity,
        pb.getBasePositionAndOrientation,
        pb.rotateVector,
        pb.invertTransform,
    )
    frame, origin, payload = pb.LINK_FRAME, (0.0, 0.0, 0.0), s.payload
    comp = rotate(
        invert(origin, s.flange_orn, physicsClientId=cid)[1], payload, physicsClientId=cid
    )
    for tick in s.script:
        for pos, orn, force in tick.commands:
            change(
                wrist,
                jointChildPivot=pos,
                jointChildFrameOrientation=orn,
                maxForce=force,
                physicsClientId=cid,
            )
        for _ in range(tick.steps):
            push(palm, -1, comp, origin, frame, physicsClientId=cid)
            step(physicsClientId=cid)
            state(wrist, physicsClientId=cid)
        velocity(obj, physicsClientId=cid)
        orn = pose(palm, physicsClientId=cid)[1]
        comp = rotate(invert(origin, orn, physicsClientId=cid)[1], payload, physicsClientId=cid)


def floor_replay(w: RawWorld, s: RawSpec) -> None:
    """Only the calls that move the physics: the floor no Python driver can go under."""
    cid, palm, wrist = w.client, w.palm, w.wrist
    change, push, step = pb.changeConstraint, pb.applyExternalForce, pb.stepSimulation
    frame, origin = pb.LINK_FRAME, (0.0, 0.0, 0.0)
    for tick in s.script:
        for pos, orn, force in tick.commands:
            change(
                wrist,
                jointChildPivot=pos,
                jointChildFrameOrientation=orn,
                maxForce=force,
                physicsClientId=cid,
            )
        comp = tick.compensation
        for _ in range(tick.steps):
            push(palm, -1, comp, origin, frame, physicsClientId=cid)
            step(physicsClientId=cid)


def time_bare(
    cid: int, spec: RawSpec, replay: Callable[[RawWorld, RawSpec], None]
) -> tuple[float, int, Vec]:
    world = raw_build(cid, spec)
    gc.collect()
    t0 = time.perf_counter()
    replay(world, spec)
    wall = time.perf_counter() - t0
    steps = sum(t.steps for t in spec.script)
    return wall, steps, pb.getBasePositionAndOrientation(world.obj, physicsClientId=cid)[0]


# ---- the benchmark ---------------------------------------------------------------------------
def measure(recipe_path: Path, rounds: int, glances: int, repetitions: int) -> dict[str, Any]:
    loaded = load_recipe(recipe_path)
    scene = InsertionScene(loaded.recipe, loaded.objects)
    glance = VerticalPress(loaded.recipe.glance.params)
    cid = pb.connect(pb.DIRECT)
    try:
        specs = {name: raw_spec(scene, name, glance, glances) for name in loaded.objects}
        best = {}
        for name, spec in specs.items():
            time_bare(cid, spec, raw_replay)  # warm-up, untimed
            time_insertctl(scene, name, glance, glances)
            sides = {
                "raw": lambda spec=spec: time_bare(cid, spec, raw_replay),
                "insertctl": lambda name=name: time_insertctl(scene, name, glance, glances),
                "floor": lambda spec=spec: time_bare(cid, spec, floor_replay),
            }
            best[name] = interleaved(sides, rounds, spec.final_obj_pos, repetitions)
        return summarize(best, scene.dt, rounds, glances, repetitions)
    finally:
        pb.disconnect(physicsClientId=cid)
        scene.close()


def board_constructions(
    recipe_path: Path, rounds: int, glances: int, repetitions: int
) -> dict[str, Any]:
    """insertctl's glance loop on each hole-board construction, interleaved in one run, for
    every object of the recipe (`scene.hole.construction`)."""
    kinds = ("trimesh", "convex_pieces")
    scenes = {k: InsertionScene(*_loaded(recipe_path, k)) for k in kinds}
    glance = VerticalPress(scenes["trimesh"].recipe.glance.params)
    out: dict[str, Any] = {}
    try:
        for name in scenes["trimesh"].geometry:
            sides = {
                k: lambda k=k, name=name: time_insertctl(scenes[k], name, glance, glances)
                for k in kinds
            }
            best = interleaved(sides, rounds, repetitions=repetitions)
            out[name] = {f"{k}_steps_per_s": round(best[k].rate) for k in kinds} | {
                "trimesh_speedup": round(best["trimesh"].rate / best["convex_pieces"].rate, 2)
            }
    finally:
        for sc in scenes.values():
            sc.close()
    return out


def _loaded(recipe_path: Path, construction: str):
    loaded = load_recipe(recipe_path, [f"scene.hole.construction={construction}"])
    return loaded.recipe, loaded.objects


def summarize(
    best: dict[str, dict[str, Best]], dt: float, rounds: int, glances: int, repetitions: int
) -> dict[str, Any]:
    def rate(side: str) -> float:  # steps per wall s over every object's best round
        return sum(b[side].work for b in best.values()) / sum(b[side].wall for b in best.values())

    per_object = {
        name: {
            "steps_per_repetition": int(b["insertctl"].work) // repetitions,
            "simulated_s_per_repetition": int(b["insertctl"].work) // repetitions * dt,
            **{f"{side}_steps_per_s": b[side].rate for side in SIDES},
            "ratio_vs_raw": b["raw"].wall / b["insertctl"].wall,  # the same steps on both
            "realtime_factor": b["insertctl"].rate * dt,
        }
        for name, b in best.items()
    }
    slow, slowest_factor = slowest({n: o["realtime_factor"] for n, o in per_object.items()})
    r = {side: rate(side) for side in SIDES}
    diff = {side: max(b[side].max_diff for b in best.values()) for side in SIDES}
    return {
        "ratio_vs_raw": r["insertctl"] / r["raw"],
        "ratio_vs_floor": r["insertctl"] / r["floor"],
        "realtime_factor": slowest_factor,
        "realtime_factor_object": slow,
        "realtime_factor_all_objects": r["insertctl"] * dt,
        "insertctl_steps_per_s": r["insertctl"],
        "raw_steps_per_s": r["raw"],
        "floor_steps_per_s": r["floor"],
        "insertctl_us_per_step": 1e6 / r["insertctl"],
        "raw_us_per_step": 1e6 / r["raw"],
        "floor_us_per_step": 1e6 / r["floor"],
        "replay_max_abs_diff_m": diff["raw"],
        "floor_max_abs_diff_m": diff["floor"],
        "insertctl_repeat_max_abs_diff_m": diff["insertctl"],
        "per_object": per_object,
        "timestep_s": dt,
        "glances": glances,
        "repetitions": repetitions,
        "rounds": rounds,
        "error": ERROR.tolist(),
        "method": (
            "per object: reset (untimed), then glances x (VerticalPress.run + lift to hover); raw = the same "
            "scene built with plain pybullet, replaying insertctl's recorded per-tick constraint commands with "
            "the per-step/per-tick calls of InsertionScene.tick; floor = changeConstraint + applyExternalForce + "
            "stepSimulation only; sides interleaved per repetition, order rotated per round; per object each "
            "side's best round, rates over the objects' best rounds; realtime_factor: the slowest object's; "
            "one core, DIRECT"
        ),
    }


def summary_lines(res: dict[str, Any]):
    yield (
        f"insertctl {res['insertctl_steps_per_s']:,.0f} steps/s ({res['insertctl_us_per_step']:.1f} us/step), "
        f"raw {res['raw_steps_per_s']:,.0f} ({res['raw_us_per_step']:.1f} us), floor {res['floor_steps_per_s']:,.0f} "
        f"({res['floor_us_per_step']:.1f} us)"
    )
    yield (
        f"ratio_vs_raw {res['ratio_vs_raw']:.3f} (target >= 0.8); realtime_factor {res['realtime_factor']:.1f}x "
        f"({res['realtime_factor_object']}, the slowest; target >= 30); replay diff {res['replay_max_abs_diff_m']:.3g} m"
    )
    for name, o in res["per_object"].items():
        yield (
            f"  {name:>12}: {o['steps_per_repetition']} steps/rep, ratio {o['ratio_vs_raw']:.3f}, "
            f"realtime {o['realtime_factor']:.1f}x"
        )


def cli_help_seconds(tries: int = 3) -> float:
    """Best wall time of `insertctl --help` in a fresh interpreter (target < 1 s)."""
    import subprocess

    best = math.inf
    for _ in range(tries):
        t = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "insertctl", "--help"], check=True, capture_output=True
        )
        best = min(best, time.perf_counter() - t)
    return best


def _options(ap) -> None:
    ap.add_argument("--recipe", type=Path, default=Path("recipes/quickstart.yaml"))
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--glances", type=int, default=3)
    ap.add_argument("--repetitions", type=int, default=5, help="resets per object and round")


def _measure(args) -> dict[str, Any]:
    res = measure(args.recipe, args.rounds, args.glances, args.repetitions)
    res["board_construction"] = board_constructions(
        args.recipe, max(2, args.rounds // 2), args.glances, max(1, args.repetitions // 2)
    )
    res["cli_help_s"] = cli_help_seconds()
    return res


def _summary(res: dict[str, Any]):
    yield from summary_lines(res)
    for name, b in res["board_construction"].items():
        yield f"{name:>14}: trimesh board {b['trimesh_steps_per_s']:,} steps/s, convex pieces {b['convex_pieces_steps_per_s']:,} ({b['trimesh_speedup']}x)"
    yield f"insertctl --help: {res['cli_help_s']:.2f} s (target < 1 s)"


# the two sides must integrate the same trajectory, or the ratio compares different work
main = bench_main(
    "insertctl.bench.glance_loop",
    __doc__,
    _options,
    _measure,
    _summary,
    ok=lambda res: math.isfinite(res["ratio_vs_raw"]) and res["replay_max_abs_diff_m"] == 0,
    at_least_one=("rounds", "glances", "repetitions"),
)


if __name__ == "__main__":
    raise SystemExit(main())
