"""Speed of the compliant-hand glances (model_o), one core, pybullet DIRECT.

* ``glances_per_s`` per primitive: glances (push-down, exploration, lift back to hover) per
  wall second in one worker process, with the settings of recipes/compliant_hand/table_ii.yaml.
* ``ratio_vs_raw``: insertctl's finger-perturbation glances against a bare replay of the same
  hand and commands. The replay runs in the world insertctl's reset built (same seed, so the
  same trajectory: checked by `replay_max_abs_diff_m`), with only the calls that drive it:
  per F/T sample the recorded wrist commands and tendon-servo set-points, per physics step the
  payload compensation, the tendon, spring and damping torques (one joint read and one batched write),
  the step and the wrist-constraint read. Everything insertctl does beyond that (F/T
  averaging, frames and noise, the primitive's bookkeeping, move interpolation) is overhead.
* ``realtime_factor_per_object``: simulated seconds per wall second of insertctl's finger
  perturbations on each of Table II's training objects (the figures above use the cuboid);
  ``realtime_factor`` is the slowest object's (a table's collection runs at their mix),
  ``realtime_factor_cuboid`` the cuboid's.
* ``bullet_step_share_of_raw``, ``bullet_us_per_step``: the share of the bare replay's wall
  time spent inside Bullet's `stepSimulation`, and its cost per physics step (one more replay
  round, timed step by step): what is left once Python is gone.

`--set` takes recipe overrides as `insertctl run --set` does (after each variant's own), so
settings can be compared on the same glances; the replay runs in the world they built.

Sides are interleaved round by round and each side's best round is kept
(`insertctl.bench.harness`).

    python -m insertctl.bench.glances --out results/bench/glances.json
"""

from __future__ import annotations

import gc
import time
from pathlib import Path

import numpy as np

from insertctl import parts
from insertctl.bench.harness import Best, bench_main, interleaved, slowest
from insertctl.recipe.loader import load_variant, typed
from insertctl.scene.scene import InsertionScene

RECIPE = Path(__file__).resolve().parents[2] / "recipes" / "compliant_hand" / "table_ii.yaml"
ERROR = np.array([0.009, 0.005, 0.05, 0.0, 0.0])  # off the hole: every glance on the surface
OBJECT = "cuboid"
SEED = 0


def _scene(variant: str, overrides: list[str], obj: str = OBJECT):
    loaded = load_variant(
        RECIPE,
        variant,
        [
            f"scene.objects=[{obj}]",
            "collect.test_objects=[]",
            f"eval.objects=[{obj}]",
            *overrides,
        ],
    )
    r = typed(loaded.recipe)
    scene = InsertionScene(r, loaded.objects)
    return scene, parts.GLANCES.get(r.glance.name).load()(r.glance.params)


def _reset(scene) -> None:
    """The scene's one object at ERROR, seeded: every round starts from the same state."""
    scene.reset(scene.recipe.scene.objects[0], ERROR, np.random.default_rng(SEED))


def run_glances(scene, glance, n: int) -> None:
    for _ in range(n):
        glance.run(scene)
        pos, yaw = scene.flange()
        scene.move_to([pos[0], pos[1], scene.hover_height()], yaw)


def time_insertctl(scene, glance, n: int) -> tuple[float, float, tuple]:
    _reset(scene)
    gc.collect()
    t0, s0 = time.perf_counter(), scene.time_s
    run_glances(scene, glance, n)
    wall = time.perf_counter() - t0
    return wall, scene.time_s - s0, scene.client.getBasePositionAndOrientation(scene.obj)[0]


def best_round(scene, glance, n: int, rounds: int) -> Best:
    """A warm-up glance, then the fastest of `rounds` rounds of `n` glances (work: sim s)."""
    time_insertctl(scene, glance, 1)
    return interleaved({"insertctl": lambda: time_insertctl(scene, glance, n)}, rounds)["insertctl"]


def record(scene, glance, n: int) -> list:
    """Per F/T sample: (wrist commands issued, servo set-points, steps, compensation)."""
    _reset(scene)
    robot, hand = scene.robot, scene.hand
    real_command, real_tick = robot.command, scene.tick
    pending, ticks = [], []

    def command(pos, orn, force):
        pending.append((tuple(pos), tuple(orn), float(force)))
        real_command(pos, orn, force)

    def tick():
        comp, k0, servo = scene.compensation, scene.steps, tuple(hand.servo)
        out = real_tick()
        ticks.append((tuple(pending), servo, scene.steps - k0, comp))
        pending.clear()
        return out

    robot.command, scene.tick = command, tick
    try:
        run_glances(scene, glance, n)
    finally:
        del robot.command, scene.tick
    return ticks


def time_raw(scene, script, in_step: list | None = None) -> tuple[float, float, tuple]:
    """The bare replay in the world of a fresh reset (same seed: the same start). With
    `in_step`, the wall time inside Bullet's steps is added to its first element (a separate
    round: the clock calls cost a little)."""
    _reset(scene)
    c, hand = scene.client, scene.hand
    body, joints, wrist, palm = hand.body, hand.finger_joints, scene.robot.constraint, scene.palm
    change, push, step, state = c.changeConstraint, c.applyExternalForce, c.stepSimulation, c.getConstraintState  # fmt: skip
    if in_step is not None:
        bullet_step, clock = step, time.perf_counter

        def step():
            t = clock()
            bullet_step()
            in_step[0] += clock() - t

    read, write, torque = c.getJointStates, c.setJointMotorControlArray, c.TORQUE_CONTROL
    frame, origin = c.LINK_FRAME, (0.0, 0.0, 0.0)
    law = hand.joint_torques  # the hand's own tendon, spring and damping law
    gc.collect()
    t0 = time.perf_counter()
    steps = 0
    for commands, servo, n, comp in script:
        for pos, orn, force in commands:
            change(wrist, jointChildPivot=pos, jointChildFrameOrientation=orn, maxForce=force)
        hand.servo = list(servo)
        for _ in range(n):
            push(palm, -1, comp, origin, frame)
            write(body, joints, torque, forces=law(*read(body, joints)))
            step()
            state(wrist)
        steps += n
        c.getBaseVelocity(scene.obj)
        c.getBasePositionAndOrientation(palm)
    wall = time.perf_counter() - t0
    return wall, steps * scene.dt, c.getBasePositionAndOrientation(scene.obj)[0]


def measure(rounds: int, glances: int, overrides: list[str]) -> dict:
    out: dict = {
        "object": OBJECT,
        "glances_per_round": glances,
        "rounds": rounds,
        "overrides": overrides,
    }
    per_primitive = {}
    for variant in ("vertical_press", "arm_tilts", "finger_perturbations"):
        scene, glance = _scene(variant, overrides)
        try:
            per_primitive[variant] = round(
                glances / best_round(scene, glance, glances, rounds).wall, 2
            )
            if variant == "finger_perturbations":
                script = record(scene, glance, glances)
                final = scene.client.getBasePositionAndOrientation(scene.obj)[0]
                sides = {
                    "insertctl": lambda s=scene, g=glance: time_insertctl(s, g, glances),
                    "raw": lambda s=scene, sc=script: time_raw(s, sc),
                }
                best = interleaved(sides, rounds, final)
                ins, raw = best["insertctl"], best["raw"]
                in_step = [0.0]
                wall, sim_raw, _ = time_raw(scene, script, in_step)
                out |= {
                    "bullet_step_share_of_raw": round(in_step[0] / wall, 3),
                    "bullet_us_per_step": round(1e6 * in_step[0] / (sim_raw / scene.dt), 1),
                    "ratio_vs_raw": round(raw.wall / ins.wall, 3),
                    "realtime_factor_cuboid": round(ins.rate, 1),
                    "sim_s_per_glance": round(ins.work / glances, 2),
                    "insertctl_wall_s_per_glance": round(ins.wall / glances, 4),
                    "raw_wall_s_per_glance": round(raw.wall / glances, 4),
                    "replay_max_abs_diff_m": max(ins.max_diff, raw.max_diff),
                    "physics_timestep_s": scene.dt,
                }
        finally:
            scene.close()
    out["glances_per_s"] = per_primitive
    # what a table's collection costs: its objects' glances differ (their board meshes, hulls)
    per_object = {}
    for obj in typed(load_variant(RECIPE, "finger_perturbations").recipe).eval.objects:
        scene, glance = _scene("finger_perturbations", overrides, obj)
        try:
            per_object[obj] = round(best_round(scene, glance, glances, rounds).rate, 1)
        finally:
            scene.close()
    out["realtime_factor_per_object"] = per_object
    # the headline is the slowest object's: a table's collection runs at its objects' mix
    out["realtime_factor_object"], out["realtime_factor"] = slowest(per_object)
    out["targets"] = {"ratio_vs_raw": ">= 0.8", "realtime_factor": ">= 30"}
    return out


def _options(ap) -> None:
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--glances", type=int, default=4)
    ap.add_argument("--set", dest="overrides", action="append", default=[])


main = bench_main(
    "insertctl.bench.glances",
    __doc__,
    _options,
    lambda args: measure(args.rounds, args.glances, args.overrides),
    lambda res: [str(res)],
    at_least_one=("rounds", "glances"),
)

if __name__ == "__main__":
    raise SystemExit(main())
