"""What the gymnasium interface costs: each environment's steps per second against the bare
episode loop it wraps, in one run.

Both sides play the same trials of the collaborative Table I recipe (the steel pair, trial k's
start and the spiral search, then `--steps` control periods with no correction, scheme A):
`bare` calls the kind's own control period (`control_step`, `verdict`, the wrench read) in a
loop, as the eval stage does; `env` calls `env.step` (the observation, the reward and `info`
around the same period). Only the control periods are timed, not the searches; interleaved
rounds, the best kept (`insertctl.bench.harness`). `ratio` is env/bare (1: the interface costs
nothing); the end states must agree exactly.

`tactile`: `insertctl/TactileInsertion-v0` on Table II's recipe (peg L, Vertical, 1 mm), its
descent after the carry, with the true in-hand pose as the belief: `bare` advances the rig's
`Descent` one control period at a time as the table's trial does (no images); `observed` does
the same and makes both pads' images at every period, the observation a hand-written loop that
reads the sensors as the environment does would make; `env` steps the environment. `ratio` is
env/observed, what the interface costs; `sensor_share` the part of the observed loop's time
that goes to the images (1 − observed/bare in rate), the sensor simulation's price.

    python -m insertctl.bench.envs [--rounds 3] [--steps 300]
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from insertctl.bench.harness import bench_main, interleaved

RECIPE = "recipes/collaborative/table_i.yaml"
TRIALS = (0, 1)


def measure_tactile(rounds: int) -> dict[str, Any]:
    from insertctl.envs.tactile_insertion import TactileInsertionEnv

    # a deeper goal than the table's, so that every round descends the whole trial time
    env = TactileInsertionEnv(
        object_name="tactile_peg_l", overrides=["kind.params.full_depth_mm=25"]
    )

    def start():
        _, info = env.reset(options={"trial": 0})
        act = np.append(info["in_hand"], 1.0)
        env.step(act)  # the carry, untimed
        return act

    def bare():
        start()
        d, n = env.descent, 0
        t0 = time.perf_counter()
        while not d.done:
            d.advance(env.per_step, 1.0)
            n += 1
        return time.perf_counter() - t0, n, [*env.rig.peg_state().centre]

    def observed():
        start()
        d, n, rng = env.descent, 0, np.random.default_rng(0)
        t0 = time.perf_counter()
        while not d.done:
            d.advance(env.per_step, 1.0)
            env.worker.images(env.rig, env.name, rng)
            n += 1
        return time.perf_counter() - t0, n, [*env.rig.peg_state().centre]

    def wrapped():
        act, n = start(), 0
        t0 = time.perf_counter()
        while True:
            _, _, term, trunc, _ = env.step(act)
            n += 1
            if term or trunc:
                break
        return time.perf_counter() - t0, n, [*env.rig.peg_state().centre]

    try:
        reference = bare()[2]
        sides = {"bare": bare, "observed": observed, "env": wrapped}
        best = interleaved(sides, rounds, reference)
    finally:
        env.close()
    observed_rate = best["observed"].rate
    return {
        "env_id": "insertctl/TactileInsertion-v0",
        "control_s": env.per_step * env.recipe.physics.timestep_s,
        "bare_steps_per_s": round(best["bare"].rate, 1),
        "observed_steps_per_s": round(observed_rate, 1),
        "env_steps_per_s": round(best["env"].rate, 1),
        "ratio": round(best["env"].rate / observed_rate, 3),
        "sensor_share": round(1 - observed_rate / best["bare"].rate, 3),
        "max_abs_diff_m": max(b.max_diff for b in best.values()),
    }


def _rates(best) -> dict:
    """The two sides' best rates, their ratio and the largest end-state difference."""
    return {
        "bare_steps_per_s": round(best["bare"].rate, 1),
        "env_steps_per_s": round(best["env"].rate, 1),
        "ratio": round(best["env"].rate / best["bare"].rate, 3),
        "max_abs_diff_m": max(b.max_diff for b in best.values()),
    }


def measure(rounds: int, steps: int) -> dict[str, Any]:
    from insertctl.envs.impedance_insertion import ImpedanceInsertionEnv
    from insertctl.episodes.collaborative import control_step, verdict

    overrides = [f"kind.params.trial_s={steps / 100 + 1:g}", "kind.params.collapse_deg=90"]
    env = ImpedanceInsertionEnv(recipe=RECIPE, overrides=overrides)
    zero = np.zeros(3, dtype=np.float32)

    def bare():
        wall, work, end = 0.0, 0, None
        for trial in TRIALS:
            env.reset(options={"trial": trial})
            scene, orn, p, rates = env.scene, env.orn, env.p, env.rates
            omega, ref_xy = np.zeros(3), env.ref_xy
            t0 = time.perf_counter()
            for _ in range(steps):
                scene.wrench()
                orn, _ = control_step(scene, orn, omega, ref_xy, p, rates)
                if verdict(scene, p):
                    break
                work += 1
            wall += time.perf_counter() - t0
            end = [*scene.tip()]
        return wall, work, end

    def wrapped():
        wall, work, end = 0.0, 0, None
        for trial in TRIALS:
            env.reset(options={"trial": trial})
            t0 = time.perf_counter()
            for _ in range(steps):
                _, _, term, trunc, _ = env.step(zero)
                if term or trunc:
                    break
                work += 1
            wall += time.perf_counter() - t0
            end = [*env.scene.tip()]
        return wall, work, end

    try:
        reference = bare()[2]
        best = interleaved({"bare": bare, "env": wrapped}, rounds, reference)
    finally:
        env.close()
    return {
        "recipe": RECIPE,
        "env_id": "insertctl/ImpedanceInsertion-v0",
        "trials": list(TRIALS),
        "steps_per_trial": steps,
        "rounds": rounds,
        **_rates(best),
        "tactile": measure_tactile(rounds),
    }


def _options(ap) -> None:
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=300, help="control periods per trial")


main = bench_main(
    "insertctl.bench.envs",
    __doc__,
    _options,
    lambda args: measure(args.rounds, args.steps),
    lambda res: [
        f"{res['env_id']}: {res['env_steps_per_s']} steps/s against the bare loop's "
        f"{res['bare_steps_per_s']} (ratio {res['ratio']}, end states differ by {res['max_abs_diff_m']} m)",
        f"{res['tactile']['env_id']}: {res['tactile']['env_steps_per_s']} steps/s against the "
        f"observing loop's {res['tactile']['observed_steps_per_s']} (ratio {res['tactile']['ratio']}; "
        f"the images take {100 * res['tactile']['sensor_share']:.0f} % of that loop, which runs "
        f"{res['tactile']['bare_steps_per_s']} steps/s without them; end states differ by "
        f"{res['tactile']['max_abs_diff_m']} m)",
    ],
    ok=lambda res: all(
        r["ratio"] >= 0.8 and r["max_abs_diff_m"] == 0 for r in (res, res["tactile"])
    ),
    at_least_one=("rounds", "steps"),
)

if __name__ == "__main__":
    raise SystemExit(main())
