"""Speed of the collaborative kind's insertion loop against a bare pybullet script of the same
arm, law and commands, and of the GMM's per-step inference.

Both sides build the steel pair of `recipes/collaborative/table_i.yaml` (the KUKA iiwa, the
peg welded at its flange, the recipe's box-ring board and physics), then run the same scripted
insertion: the reference orientation tilted 4° about x, the tip's reference lowered from 5 mm
above the board to 25 mm below it at 20 mm/s and the orientation turned back at 0.02 rad/s,
both updated at the control rate (100 Hz), the wrist wrench read at each control step, the
Cartesian impedance law of eqs. (5)–(6) at every physics step (the recipe's 200 Hz).

* ``insertctl``: `PegOnArm` and `ImpedanceArm` (`set_tip_reference`, `advance`, `wrench` with
  the recipe's F/T sensor: the mean of every step's reading, bias and noise), as the episodes
  run them.
* ``raw``: plain pybullet calls and the law written out inline with numpy, reading the weld
  every step as the sensor does, on a second world built the same way.
* ``physics``: the raw side's time inside `stepSimulation` alone: what no code above Bullet
  can go below.

`ratio_vs_raw` is raw's wall time over insertctl's (target >= 0.8), `realtime_factor` simulated
seconds per wall second of insertctl on one core (target >= 30). Sides are interleaved round by
round and each side's best round kept. `gmr_step_us` and `sample_step_us`: one GMR and one
conditional sample of a 6-component GMM over (φ ∈ R⁶, ω ∈ R³), per query (target < 20 each).

    python -m insertctl.bench.collaborative --out results/bench/collaborative.json
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from insertctl.bench.harness import bench_main
from insertctl.controller.orientation import rotate_by
from insertctl.episodes.collaborative import CollaborativeWorker, Rates
from insertctl.model.gmm import ConditionalGMM
from insertctl.recipe.loader import load_recipe, typed
from insertctl.scene.client import import_pybullet
from insertctl.scene.impedance_arm import FLANGE_LINK

pb = import_pybullet()  # quiet
RECIPE = Path("recipes/collaborative/table_i.yaml")
TILT_RAD = math.radians(4.0)
SECONDS = 6.0


def _setup(recipe_path: Path):
    loaded = load_recipe(recipe_path)
    typed(loaded.recipe)
    worker = CollaborativeWorker(loaded.recipe, loaded.objects, [], {})
    rates = Rates.of(loaded.recipe.physics.timestep_s, loaded.recipe.kind.params.control_hz)
    return worker, rates


def _commands(scene, rates) -> list[tuple[list[float], tuple]]:
    """(tip reference, orientation) per control step."""

    c = scene.client
    orn = c.multiplyTransforms([0, 0, 0], c.getQuaternionFromEuler([TILT_RAD, 0, 0]), [0, 0, 0], scene.down)[1]  # fmt: skip
    out = []
    for k in range(int(round(SECONDS / rates.control_dt))):
        z = max(scene.top_z + 0.005 - 0.02 * k * rates.control_dt, scene.top_z - 0.025)
        out.append(([*scene.hole_xy, z], orn))
        turned = rotate_by(orn, np.array([-0.02, 0.0, 0.0]), rates.control_dt, c)
        # stop turning once aligned
        orn = turned if k * rates.control_dt * 0.02 < TILT_RAD else orn
    return out


def run_insertctl(scene, state, commands, per_control: int) -> tuple[float, np.ndarray]:
    scene.reset(state)
    scene.sensor_rng = np.random.default_rng(0)
    t = time.perf_counter()
    for tip, orn in commands:
        scene.set_tip_reference(tip, orn)
        scene.advance(per_control)
        scene.wrench()
        scene.depth()
    wall = time.perf_counter() - t
    return wall, scene.tip()


class Raw:
    """The bare loop: plain pybullet calls and the law inline, on a world built the same way
    (a second `PegOnArm` in its own client; building is not timed)."""

    def __init__(self, scene, state: int) -> None:
        self.scene, self.state = scene, state
        self.k = {"physicsClientId": scene.client.id}
        self.arm, self.peg, self.weld, self.link = (
            scene.arm.body,
            scene.peg,
            scene.weld,
            FLANGE_LINK,
        )
        a = scene.arm
        self.point, self.offset, self.q0 = a.jacobian_point, a.flange_offset, a.q0
        p = a.params
        self.K = np.array([p.stiffness_n_m] * 3 + [p.stiffness_nm_rad] * 3)
        self.D = p.damping_factor * np.sqrt(self.K)
        self.kn = p.null_space_gain_nm_rad
        self.payload = a.payload
        self.length = scene.length

    def run(self, commands, per_control: int) -> tuple[float, float, np.ndarray]:
        """(wall s, of it in stepSimulation, final tip)."""
        k, arm, link = self.k, self.arm, self.link
        self.scene.reset(self.state)
        zeros, joints = [0.0] * 7, list(range(7))
        mass, along = self.payload
        in_physics = 0.0
        acc = [0.0] * 6
        t0 = time.perf_counter()
        for tip, orn in commands:
            axis = np.array(pb.getMatrixFromQuaternion(orn, **k))[[2, 5, 8]]
            ref_pos = np.asarray(tip) - self.length * axis
            a, b, c, d = orn
            for _ in range(per_control):
                st = pb.getJointStates(arm, joints, **k)
                q = [s[0] for s in st]
                qd_list = [s[1] for s in st]
                qd = np.array(qd_list)
                ls = pb.getLinkState(arm, link, computeForwardKinematics=1, **k)
                rot = np.array(pb.getMatrixFromQuaternion(ls[5], **k)).reshape(3, 3)
                pos = rot @ self.offset + ls[4]
                jl, ja = pb.calculateJacobian(arm, link, self.point, q, zeros, zeros, **k)
                jac = np.array((*jl, *ja))
                x, y, z, w = ls[5]
                rel = (-w * a + x * d - y * c + z * b, -w * b + x * c + y * d - z * a,
                       -w * c - x * b + y * a + z * d, w * d + x * a + y * b + z * c)  # fmt: skip
                err = np.empty(6)
                err[:3] = pos - ref_pos
                err[3:] = _angle_axis(rel)
                wrench = -self.K * err - self.D * (jac @ qd)
                wrench[2] += mass * 9.81
                wrench[3] += rot[1, 2] * along * mass * 9.81
                wrench[4] -= rot[0, 2] * along * mass * 9.81
                posture = self.kn * (self.q0 - q) - 2 * math.sqrt(self.kn) * qd
                # the null-space posture folded into the one Jᵀ product
                wrench -= np.linalg.solve(jac @ jac.T, jac @ posture)
                tau = jac.T @ wrench + posture
                tau += pb.calculateInverseDynamics(arm, q, qd_list, zeros, **k)
                pb.setJointMotorControlArray(
                    arm, joints, pb.TORQUE_CONTROL, forces=tau.tolist(), **k
                )
                s0 = time.perf_counter()
                pb.stepSimulation(**k)
                in_physics += time.perf_counter() - s0
                r = pb.getConstraintState(self.weld, **k)  # the sensor averages every step
                for i in range(6):
                    acc[i] += r[i]
            mean = [v / per_control for v in acc]
            acc = [0.0] * 6
            pos, q = pb.getBasePositionAndOrientation(self.peg, **k)
            rot = np.array(pb.getMatrixFromQuaternion(q, **k)).reshape(3, 3)
            self.reading = np.concatenate([mean[:3], rot @ np.array(mean[3:])])
        wall = time.perf_counter() - t0
        pos, q = pb.getBasePositionAndOrientation(self.peg, **k)
        axis = np.array(pb.getMatrixFromQuaternion(q, **k))[[2, 5, 8]]
        return wall, in_physics, np.array(pos) + axis * self.length / 2


def _angle_axis(q) -> np.ndarray:
    x, y, z, w = q
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return np.array([2 * x, 2 * y, 2 * z])
    return np.array([x, y, z]) * (2 * math.atan2(s, w) / s)


def gmm_step_us(queries: int = 2000, rounds: int = 5) -> dict[str, float]:
    """Per-query µs of GMR and of a conditional sample, K = 6 over (φ, ω), best of rounds."""
    from sklearn.mixture import GaussianMixture

    rng = np.random.default_rng(0)
    phi = rng.normal(0, [1, 1, 3, 0.1, 0.1, 0.01], size=(3000, 6))
    omega = np.column_stack([-2 * phi[:, 3], -2 * phi[:, 4], 0.1 * phi[:, 5]])
    omega += rng.normal(0, 0.01, omega.shape)
    gmm = GaussianMixture(6, covariance_type="full", random_state=0).fit(np.hstack([phi, omega]))
    cond = ConditionalGMM.from_sklearn(gmm, in_dims=6)
    probes = phi[:queries]
    best = {"gmr_step_us": math.inf, "sample_step_us": math.inf}
    for _ in range(rounds):
        t = time.perf_counter()
        for x in probes:
            cond.gmr(x)
        best["gmr_step_us"] = min(best["gmr_step_us"], (time.perf_counter() - t) / queries * 1e6)
        t = time.perf_counter()
        for x in probes:
            cond.sample(x, rng)
        best["sample_step_us"] = min(
            best["sample_step_us"], (time.perf_counter() - t) / queries * 1e6
        )
    return {k: round(v, 2) for k, v in best.items()}


def measure(recipe_path: Path, rounds: int) -> dict[str, Any]:
    worker, rates = _setup(recipe_path)
    try:
        scene, state = worker.scene_for("steel_peg")
        other = type(worker)(worker.recipe, worker.objects, [], {})
        raw_scene, raw_state = other.scene_for("steel_peg")
        raw = Raw(raw_scene, raw_state)
        commands = _commands(scene, rates)
        sim_s = len(commands) * rates.control_dt
        best = {"insertctl": math.inf, "raw": math.inf, "physics": math.inf}
        tips = {}
        for r in range(rounds):
            order = ["insertctl", "raw"] if r % 2 == 0 else ["raw", "insertctl"]
            for side in order:
                if side == "insertctl":
                    wall, tips[side] = run_insertctl(scene, state, commands, rates.per_control)
                else:
                    wall, physics, tips[side] = raw.run(commands, rates.per_control)
                    best["physics"] = min(best["physics"], physics)
                best[side] = min(best[side], wall)
        depth_mm = (scene.top_z - tips["insertctl"][2]) * 1e3
        other.close()
    finally:
        worker.close()
    return {
        "recipe": str(recipe_path),
        "sim_s": round(sim_s, 3),
        "physics_hz": round(1 / rates.dt, 3),
        "control_hz": round(1 / rates.control_dt, 3),
        "rounds": rounds,
        "insertctl_wall_s": round(best["insertctl"], 4),
        "raw_wall_s": round(best["raw"], 4),
        "physics_wall_s": round(best["physics"], 4),
        "ratio_vs_raw": round(best["raw"] / best["insertctl"], 3),
        "realtime_factor": round(sim_s / best["insertctl"], 2),
        "realtime_factor_raw": round(sim_s / best["raw"], 2),
        "realtime_factor_physics_only": round(sim_s / best["physics"], 2),
        "final_depth_mm": round(depth_mm, 3),
        "replay_max_abs_diff_m": float(np.abs(tips["insertctl"] - tips["raw"]).max()),
    }


def _options(ap) -> None:
    ap.add_argument("--recipe", type=Path, default=RECIPE)
    ap.add_argument("--rounds", type=int, default=5)


def _summary(res: dict):
    yield (
        f"collaborative insertion loop: ratio_vs_raw {res['ratio_vs_raw']} (target >= 0.8), "
        f"realtime {res['realtime_factor']}x (target >= 30; raw {res['realtime_factor_raw']}x, "
        f"Bullet's step alone {res['realtime_factor_physics_only']}x); "
        f"GMR {res['gmr_step_us']} µs, sample {res['sample_step_us']} µs (target < 20)"
    )


main = bench_main(
    "insertctl.bench.collaborative",
    __doc__,
    _options,
    lambda args: measure(args.recipe, args.rounds) | gmm_step_us(),
    _summary,
    # the target is the loop's: insertctl's collaborative loop within 0.8 of the bare loop's speed
    ok=lambda res: math.isfinite(res["ratio_vs_raw"]) and res["ratio_vs_raw"] >= 0.8,
    at_least_one=("rounds",),
)

if __name__ == "__main__":
    raise SystemExit(main())
