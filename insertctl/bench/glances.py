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
* ``realtime_factor``: simulated seconds per wall second of insertctl's finger perturbations.
* ``realtime_factor_per_object``: the same for each of Table II's training objects (the ones
  above use the cuboid): a table's collection and evaluation run at their mix.
* ``bullet_step_share_of_raw``, ``bullet_us_per_step``: the share of the bare replay's wall
  time spent inside Bullet's `stepSimulation`, and its cost per physics step (one more replay
  round, timed step by step): what is left once Python is gone.

`--set` takes recipe overrides as `insertctl run --set` does (after each variant's own), so
settings can be compared on the same glances; the replay runs in the world they built.

Sides are interleaved round by round and each side's best round is kept (the machine's speed
drifts between minutes).

    python -m insertctl.bench.glances --out results/bench/glances.json
"""

from __future__ import annotations

import argparse
import gc
import math
import time
from pathlib import Path

import numpy as np

from insertctl import parts
from insertctl.atomic import write_json
from insertctl.bench.provenance import stamp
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


def best_round(scene, glance, n: int, rounds: int) -> tuple[float, float]:
    """A warm-up glance, then the fastest of `rounds` rounds of `n` glances: (wall s, sim s)."""
    time_insertctl(scene, glance, 1)
    return min(time_insertctl(scene, glance, n)[:2] for _ in range(rounds))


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
        comp, k0, servo = tuple(scene._link_compensation), scene._step_index, tuple(hand.servo)
        out = real_tick()
        ticks.append((tuple(pending), servo, scene._step_index - k0, comp))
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
    r, k, rest, e0, kt, tmax = hand.r, hand.k, hand._rest_torque, hand._e0, hand.kt, hand.t_max
    d = hand.c
    gc.collect()
    t0 = time.perf_counter()
    steps = 0
    for commands, servo, n, comp in script:
        for pos, orn, force in commands:
            change(wrist, jointChildPivot=pos, jointChildFrameOrientation=orn, maxForce=force)
        for _ in range(n):
            push(palm, -1, comp, origin, frame)
            states = read(body, joints)
            q = [s[0] for s in states]
            t = []
            for f in range(3):
                v = kt[f] * (servo[f] - (r[2 * f] * q[2 * f] + r[2 * f + 1] * q[2 * f + 1] - e0[f]))
                t.append(0.0 if v < 0.0 else (tmax[f] if v > tmax[f] else v))
            write(
                body,
                joints,
                torque,
                forces=[
                    r[j] * t[j // 2] + rest[j] - k[j] * q[j] - d[j] * states[j][1] for j in range(6)
                ],
            )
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
                glances / best_round(scene, glance, glances, rounds)[0], 2
            )
            if variant == "finger_perturbations":
                script = record(scene, glance, glances)
                final = scene.client.getBasePositionAndOrientation(scene.obj)[0]
                ins, raw, diff, sim = math.inf, math.inf, 0.0, 0.0
                for i in range(rounds):
                    sides = ("insertctl", "raw") if i % 2 == 0 else ("raw", "insertctl")
                    for side in sides:
                        if side == "insertctl":
                            wall, sim, pos = time_insertctl(scene, glance, glances)
                            ins = min(ins, wall)
                        else:
                            wall, _, pos = time_raw(scene, script)
                            raw = min(raw, wall)
                        diff = max(diff, *(abs(a - b) for a, b in zip(pos, final, strict=True)))
                in_step = [0.0]
                wall, sim_raw, _ = time_raw(scene, script, in_step)
                out |= {
                    "bullet_step_share_of_raw": round(in_step[0] / wall, 3),
                    "bullet_us_per_step": round(1e6 * in_step[0] / (sim_raw / scene.dt), 1),
                    "ratio_vs_raw": round(raw / ins, 3),
                    "realtime_factor": round(sim / ins, 1),
                    "sim_s_per_glance": round(sim / glances, 2),
                    "insertctl_wall_s_per_glance": round(ins / glances, 4),
                    "raw_wall_s_per_glance": round(raw / glances, 4),
                    "replay_max_abs_diff_m": diff,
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
            wall, sim = best_round(scene, glance, glances, rounds)
            per_object[obj] = round(sim / wall, 1)
        finally:
            scene.close()
    out["realtime_factor_per_object"] = per_object
    out["targets"] = {"ratio_vs_raw": ">= 0.8", "realtime_factor": ">= 30"}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m insertctl.bench.glances", description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("results/bench/glances.json"))
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--glances", type=int, default=4)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    result = measure(args.rounds, args.glances, args.overrides)
    stamp(result, t0, argv, "insertctl.bench.glances")
    write_json(args.out, result)
    print(result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
