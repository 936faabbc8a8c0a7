"""Speed of the residual-RL training loop (compliant-hand paper III-G/H), one process.

The ResRL + CL agent of `recipes/compliant_hand/table_iii.yaml` (its TD3 settings and a TCN
trunk of the recipe's bootstrap size) plays training episodes through the glance environment
on the recipe's training objects, as the train stage runs it:

* ``updates_per_s``: TD3 updates (a prioritized batch, twin critics, every `policy_delay`-th
  an actor step and the Polyak moves) per second, on a full warm buffer.
* ``glances_per_s``: glances per second of the environment inside training (acting included,
  learning not).
* ``learner_share``: the share of a training run's wall time (after the buffer's warm-up)
  spent in the learner's updates; the rest is simulation and acting. Near 1 the simulation
  waits for the learner, near 0 the learner for the simulation.
* ``env_workers_speedup``: the same episodes played by 2 environment workers (processes,
  as the train stage's rounds use them) against one process, beside ``calibration_speedup``,
  what 2 processes give on pure-Python work on this machine in the same run.

    python -m insertctl.bench.rl --out results/bench/rl.json
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from insertctl.bench.calibration import calibration_speedup
from insertctl.bench.harness import bench_main
from insertctl.model.td3 import TD3, Policy, weights
from insertctl.recipe.loader import load_recipe, typed
from insertctl.training.rl import RLTrainer, RolloutPool, rollout_setup, training_env

RECIPE = Path(__file__).resolve().parents[2] / "recipes" / "compliant_hand" / "table_iii.yaml"


def _agent_and_env(episodes: int):
    import torch

    torch.set_num_threads(1)  # one process, one core (as the train stage runs it)
    loaded = load_recipe(RECIPE)
    recipe = typed(loaded.recipe)
    models = {m.key: m for m in recipe.train.models}
    policy = models["resrl_cl_policy"].params.model_copy(
        update={"method": "rl", "episodes": episodes, "frozen_episodes": 0, "curriculum": None}
    )
    boot = models[policy.bootstrap].params
    arch = {"inputs": 6, "channels": boot.channels, "blocks": boot.blocks,
            "kernel_size": boot.kernel_size, "dropout": 0.0}  # fmt: skip
    k = recipe.glance.params.n_bins
    agent = TD3(policy.td3, arch, (k, 6), seed=recipe.seed)
    env = training_env(recipe, loaded.objects)
    trainer = RLTrainer(env, agent, policy, seed=recipe.seed)
    return trainer, policy, (recipe, loaded.objects, arch)


def measure(episodes: int, updates: int) -> dict:
    """Episodes until the buffer passes the warm-up (not timed), then `episodes` timed
    training episodes, then `updates` updates alone."""
    trainer, policy, _ = _agent_and_env(10_000)
    agent = trainer.agent
    real_update = agent.update
    spent = {"learner_s": 0.0, "updates": 0}

    def timed_update():
        t = time.perf_counter()
        out = real_update()
        spent["learner_s"] += time.perf_counter() - t
        spent["updates"] += out is not None
        return out

    try:
        while len(agent.buffer) < agent.p.warmup_transitions:
            trainer.train_round()
        agent.update = timed_update
        t0 = time.perf_counter()
        glances, first = 0, trainer.episode
        while trainer.episode < first + episodes:
            glances += sum(r["n_glances"] for r in trainer.train_round())
        wall = time.perf_counter() - t0
        sim_wall = wall - spent["learner_s"]
        agent.update = real_update
        t1 = time.perf_counter()
        for _ in range(updates):
            real_update()
        per_update = (time.perf_counter() - t1) / updates
    finally:
        trainer.env.close()
    return {
        "recipe": str(RECIPE.relative_to(RECIPE.parents[2])),
        "episodes": episodes,
        "glances": glances,
        "updates_in_training": spent["updates"],
        "updates_per_step": policy.td3.updates_per_step,
        "batch_size": policy.td3.batch_size,
        "train_wall_s": round(wall, 2),
        "updates_per_s": round(1.0 / per_update, 1),
        "glances_per_s": round(glances / sim_wall, 2),
        "learner_share": round(spent["learner_s"] / wall, 3),
        "rollout_batch": policy.rollout_batch,
    }


def measure_workers(episodes: int) -> dict:
    """The same `episodes` training episodes (no learning) played in this process and by 2
    environment workers, after each has built its environment."""

    trainer, _, (recipe, objects, arch) = _agent_and_env(10_000)
    ids = list(range(1000, 1000 + episodes))
    try:
        trainer.rollout.policy = Policy.of(trainer.agent)
        trainer.rollout.play(999, None)  # (the first episode builds caches)
        t = time.perf_counter()
        alone = [trainer.rollout.play(i, None) for i in ids]
        one = time.perf_counter() - t
    finally:
        trainer.env.close()
    setup = rollout_setup(recipe, objects, trainer.agent, arch, None, recipe.seed)
    state = weights(trainer.agent)
    with RolloutPool(setup, 2) as pool:
        pool.play([998, 999], None, state)  # both workers started
        t = time.perf_counter()
        shared = pool.play(ids, None, state)
        two = time.perf_counter() - t
    if [r for r, _ in shared] != [r for r, _ in alone]:
        raise RuntimeError("the workers played other episodes than one process")
    return {
        "worker_episodes": episodes,
        "env_workers": 2,
        "env_workers_speedup": round(one / two, 2),
        "calibration_speedup": round(calibration_speedup(), 2),
    }


def _options(ap) -> None:
    ap.add_argument("--episodes", type=int, default=8, help="Timed training episodes.")
    ap.add_argument("--updates", type=int, default=100)


def _summary(res: dict):
    yield (
        f"rl training loop: {res['updates_per_s']} updates/s, {res['glances_per_s']} glances/s, "
        f"learner share {res['learner_share']} of {res['train_wall_s']} s; 2 environment "
        f"workers {res['env_workers_speedup']}x (calibration {res['calibration_speedup']}x)"
    )


main = bench_main(
    "insertctl.bench.rl",
    __doc__,
    _options,
    lambda args: measure(args.episodes, args.updates) | measure_workers(args.episodes),
    _summary,
    ok=lambda res: bool(np.isfinite(res["learner_share"])),
    at_least_one=("episodes", "updates"),
)

if __name__ == "__main__":
    raise SystemExit(main())
