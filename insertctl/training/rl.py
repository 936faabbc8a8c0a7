"""Training episodes of the compliant-hand paper's RL methods (Sec. III-G..I, IV-C) on the
glance environment, resumable from a checkpoint.

Methods:
* ``rl``: a_t = pi_phi(o_t, a_{t-1}), the policy alone.
* ``resrl``: eq. (4), a_t = pi_f(f_t) + pi_phi(o_t, a_{t-1}) on position (pi_f: Direct Force
  Control, eq. 1, on the glance's push-down force), the orientation from pi_phi alone. The
  replay stores pi_phi's own action (the prior is part of what it acts on); the next state's
  a_{t-1} is the executed sum, as the environment's observation has it.

Episode i draws its object (from the curriculum's current level where there is one) and its
initial error from a generator seeded by (seed, i), so a run and a run resumed from its
checkpoint play the same episodes. The actor is frozen for the first `frozen_episodes` (the
paper: 30) while the critics learn.

`bootstrap_actor` starts the actor from an SL model as the paper does (the TCN of eq. 2,
trained on the glances of a random policy): the TCN's weights and normalisation become the
actor's trunk, and its head is fitted to the SL action a = clip(-e~ / step bounds) on those
glances.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from insertctl import parts
from insertctl.controller.dfc import DirectForceController
from insertctl.controller.params import DFCParams
from insertctl.envs.glance_insertion import GlanceInsertionEnv
from insertctl.episodes.glance_episode import sample_error
from insertctl.model.curriculum import Curriculum
from insertctl.model.params import RLTrainParams, TD3ModelParams
from insertctl.model.tcn import observations, tcn_state
from insertctl.model.td3 import TD3, Policy, weights
from insertctl.runner.worker import exit_with_parent, pack_recipe, unpack_recipe
from insertctl.scene.scene import InsertionScene
from insertctl.units import m_to_mm, rad_to_deg


def _save_atomic(path: Path, state: dict) -> None:
    import torch

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        torch.save(state, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class Rollout:
    """Plays training episodes with a copy of the actor, learning nothing: the part of
    training that runs in the environment workers. Episode i draws its pair, its error and
    its exploration noise from generators seeded by (seed, i), so it is the same episode in
    whichever process plays it."""

    def __init__(self, env, policy: Policy | None, seed: int, prior: Callable | None) -> None:
        self.env, self.policy, self.seed, self.prior = env, policy, int(seed), prior

    def _prior(self, info: dict | None) -> np.ndarray:
        """pi_f's action on the glance the environment's `info` reports, in the actor's
        [-1, 1] scale on position (0 on yaw, eq. 4); zero without a prior or a glance."""
        out = np.zeros(3)
        if self.prior is not None and info is not None and "pushdown_force_n" in info:
            dx, dy = self.prior(info)[:2]
            out[0], out[1] = dx / self.env.step_m, dy / self.env.step_m
        return out

    def _action(self, info: dict | None, a_rl: np.ndarray, prior=None) -> np.ndarray:
        """The executed action in [-1, 1]^3: pi_phi's, plus pi_f's on position (eq. 4), from
        the glance the environment's `info` reports (or `prior`, `_prior(info)`)."""
        a = a_rl.astype(np.float64)
        if self.prior is not None:
            p = self._prior(info) if prior is None else prior
            a[0] += p[0]
            a[1] += p[1]
        return np.clip(a, -1.0, 1.0)

    def play(self, i: int, pairs: list | None, explore: bool = True) -> tuple[dict, list[dict]]:
        """Episode i with (object, hole) drawn from `pairs` (None: each training object in its
        own hole): its log row and its transitions, in order. The environment is driven by
        its `reset(options=...)` and `step()` alone."""
        env, policy = self.env, self.policy
        rng = np.random.default_rng([self.seed, i])
        if pairs is None:
            obj = hole = env.objects[int(rng.integers(len(env.objects)))]
        else:
            obj, hole = pairs[int(rng.integers(len(pairs)))]
        error = sample_error(rng, env.recipe.uncertainty)
        options = {"object_name": obj, "hole": hole, "error": error, "run_seed": [self.seed, i, 1]}
        noise_rng = np.random.default_rng([self.seed, i, 2])
        obs_flat, info = env.reset(options=options)
        prev = np.zeros(3, np.float32)
        ret, transitions = 0.0, []
        done = bool(info["outcome"])  # a first glance that exploded ends the episode at once
        k = env.recipe.glance.params.n_bins
        prior = self._prior(info)
        while not done:
            obs = obs_flat[: k * 6].reshape(k, 6)  # the glance, without the previous action
            a_rl = policy.act(obs, prev, noise_rng, explore=explore, prior=prior)
            a = self._action(info, a_rl, prior)
            obs_flat, reward, terminated, truncated, next_info = env.step(a)
            done = terminated or truncated
            ret += reward
            next_prior = self._prior(next_info)
            transitions.append(
                dict(
                    obs=obs, prev_action=prev, action=a_rl, reward=reward,
                    next_obs=obs_flat[: k * 6].reshape(k, 6),
                    next_prev_action=a, error=info["error"], next_error=next_info["error"],
                    done=float(terminated), prior=prior.astype(np.float32),
                    next_prior=next_prior.astype(np.float32),
                )
            )  # fmt: skip
            prev, info, prior = a.astype(np.float32), next_info, next_prior
        row = {
            "episode": i,
            "object_name": obj,
            "hole": hole,
            "outcome": info["outcome"],
            "success": info["outcome"] == "success",
            "return": round(float(ret), 6),
            "n_glances": int(info["n_glances"]),
        }
        return row, transitions


class RLTrainer:
    """The learner: plays rounds of `rollout_batch` training episodes (in this process, or on
    a `RolloutPool` of environment workers) with the actor as it is at the round's start, then
    stores their transitions and updates the TD3 agent in episode order."""

    def __init__(
        self,
        env,
        agent: TD3,
        params: RLTrainParams,
        seed: int,
        prior: Callable | None = None,
        checkpoint: Path | None = None,
        pool: RolloutPool | None = None,
    ) -> None:
        if params.method == "resrl" and prior is None:
            raise ValueError("resrl needs the DFC prior pi_f")
        self.env, self.agent, self.p, self.seed = env, agent, params, int(seed)
        self.prior = prior if params.method == "resrl" else None
        self.rollout = Rollout(env, None, self.seed, self.prior)
        self.pool = pool
        self.checkpoint = checkpoint
        self.curriculum = Curriculum(params.curriculum) if params.curriculum else None
        self.log: list[dict] = []
        self.episode = 0
        if checkpoint is not None and checkpoint.exists():
            self._load(checkpoint)

    # ---- checkpoints ---------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "agent": self.agent.state_dict(),
            "curriculum": self.curriculum.state_dict() if self.curriculum else None,
            "episode": self.episode,
            "log": list(self.log),
            "seed": self.seed,
            "method": self.p.method,
            "sees_prior": self.agent.sees_prior,
        }

    def _load(self, path: Path) -> None:
        import torch

        state = torch.load(path, weights_only=False)
        mine = (self.seed, self.p.method, self.agent.sees_prior)
        if (state["seed"], state["method"], state.get("sees_prior", False)) != mine:
            raise ValueError(
                f"{path}: a checkpoint of another run (seed {state['seed']}, {state['method']}); "
                "remove it to start afresh"
            )
        self.agent.load_state_dict(state["agent"])
        if self.curriculum and state["curriculum"]:
            self.curriculum.load_state_dict(state["curriculum"])
        self.episode = int(state["episode"])
        self.log = list(state["log"])

    def save(self) -> None:
        if self.checkpoint is not None:
            _save_atomic(self.checkpoint, self.state_dict())

    # ---- rounds --------------------------------------------------------------------------
    def train_round(self) -> list[dict]:
        """The next round's episodes, played and learnt from; their log rows."""
        first = self.episode
        ids = list(range(first, min(first + self.p.rollout_batch, self.p.episodes)))
        pairs = self.curriculum.pairs if self.curriculum is not None else None
        level = self.curriculum.level + 1 if self.curriculum is not None else 0
        if self.pool is not None:
            played = self.pool.play(ids, pairs, weights(self.agent))
        else:
            self.rollout.policy = Policy.of(self.agent)
            played = [self.rollout.play(i, pairs) for i in ids]
        rows = []
        for i, (row, transitions) in zip(ids, played, strict=True):
            agent = self.agent
            agent.frozen = i < self.p.frozen_episodes
            losses = []
            for transition in transitions:
                agent.store(**transition)
                for _ in range(self.p.td3.updates_per_step):
                    out = agent.update()
                    if out is not None:
                        losses.append(out["critic_loss"])
            row = {
                **{k: row[k] for k in ("episode", "object_name", "hole")},
                "level": level,
                "frozen": agent.frozen,
                **{k: row[k] for k in ("outcome", "success", "return", "n_glances")},
                "critic_loss": float(np.mean(losses)) if losses else None,
            }
            if self.curriculum is not None:
                self.curriculum.record(row["success"])
            self.episode += 1
            rows.append(row)
        return rows

    def run(self, on_episode: Callable[[dict], None] | None = None) -> list[dict]:
        """Train to `episodes`, from the checkpoint where there is one; a checkpoint at the end
        of the round that passes each multiple of `checkpoint_every`, and at the end."""
        every = self.p.checkpoint_every
        while self.episode < self.p.episodes:
            before = self.episode
            for row in self.train_round():
                self.log.append(row)
                if on_episode is not None:
                    on_episode(row)
            if self.episode // every > before // every or self.episode == self.p.episodes:
                self.save()
        return self.log


# ---- environment workers -------------------------------------------------------------------
_WORKER: list = []  # the worker process's Rollout


def _start_worker(setup: dict) -> None:
    import signal

    import torch

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the learner stops the pool on Ctrl-C
    exit_with_parent()
    torch.set_num_threads(1)
    env = training_env(*unpack_recipe(setup["recipe_json"], setup["objects_json"]))
    policy = Policy.build(setup["arch"], tuple(setup["hidden"]), setup["noise"])
    prior = dfc_prior(setup["prior"]) if setup["prior"] else None
    _WORKER[:] = [Rollout(env, policy, setup["seed"], prior)]


def _play_in_worker(i: int, pairs, weights_: dict) -> tuple[dict, list[dict]]:
    rollout = _WORKER[0]
    rollout.policy.load(weights_)
    return rollout.play(i, pairs)


class RolloutPool:
    """Environment workers: processes that each build the training environment once and play
    a round's episodes with the learner's weights of that round (several workers feeding one
    learner). The results come back in episode order, whichever worker played them."""

    def __init__(self, setup: dict, workers: int) -> None:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        self.executor = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=mp.get_context("spawn"),
            initializer=_start_worker,
            initargs=(setup,),
        )

    def play(self, ids: list[int], pairs, weights_: dict) -> list[tuple[dict, list[dict]]]:
        futures = [self.executor.submit(_play_in_worker, i, pairs, weights_) for i in ids]
        return [f.result() for f in futures]

    def close(self) -> None:
        self.executor.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> RolloutPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def rollout_setup(
    recipe, objects: dict, agent: TD3, arch: dict, prior: dict | None, seed: int
) -> dict:
    """What an environment worker builds its Rollout from, as plain data."""

    recipe_json, objects_json = pack_recipe(recipe, objects)
    return {
        "recipe_json": recipe_json,
        "objects_json": objects_json,
        "arch": arch,
        "hidden": list(agent.p.actor_hidden),
        "noise": agent.p.exploration_noise,
        "prior": prior,
        "seed": int(seed),
    }


def dfc_prior(prior: dict) -> Callable:
    """pi_f of eq. (4): Direct Force Control with the fitted K_p (`prior`: kp_mm_per_n,
    max_step_mm), on the push-down force and wrist yaw of the glance environment's `info`."""

    dfc = DirectForceController(
        DFCParams(kp_source="trained", max_step_mm=prior["max_step_mm"]),
        {"dfc_gain": {"kp_mm_per_n": list(prior["kp_mm_per_n"])}},
    )
    return lambda info: dfc.on_reading(info["pushdown_force_n"], info["flange_yaw_rad"])


def sl_actions(sl_model: dict, agent: TD3, glances: np.ndarray, step_bounds) -> np.ndarray:
    """SL's action on each glance, eq. (2), in [-1, 1]^3: clip(-e~ / bounds), e~ the TCN's
    estimate (with the SL model's trunk and normalisation already in the actor)."""
    import torch

    arrays = sl_model["arrays"]
    with torch.no_grad():
        emb = agent.actor.tcn(agent._obs(glances))
    y_mid = torch.as_tensor(np.asarray(arrays["y_mid"], np.float32))
    y_half = torch.as_tensor(np.asarray(arrays["y_half"], np.float32))
    bounds = torch.as_tensor(np.asarray(step_bounds, np.float32))
    return (-(emb * y_half + y_mid) / bounds).clamp(-1.0, 1.0).numpy()


def executed_actions(agent: TD3, glances: np.ndarray, prior: np.ndarray | None) -> np.ndarray:
    """The action the agent executes on each glance as a first glance (a_{t-1} = 0), in
    [-1, 1]^3: the actor's, plus the prior's where the method has one (eq. 4)."""
    import torch

    with torch.no_grad():
        emb = agent.actor.tcn(agent._obs(glances))
        p = None if prior is None else torch.as_tensor(prior, dtype=torch.float32)
        a = agent.actor.from_embedding(emb, torch.zeros((len(emb), 3)), p).numpy()
    a = a.astype(np.float64)
    if prior is not None:
        a = a + prior
    return np.clip(a, -1.0, 1.0)


def prior_actions(prior: Callable, rows, step_m: float) -> np.ndarray:
    """pi_f's action on each collected glance (its push-down force and wrist yaw), scaled to
    the actor's [-1, 1] on position (0 on yaw, as eq. (4) adds it on position only)."""
    out = np.zeros((len(rows), 3))
    for i, (fx, fy, yaw) in enumerate(rows[["f_x_n", "f_y_n", "flange_yaw_rad"]].to_numpy()):
        out[i, :2] = (
            prior({"pushdown_force_n": np.array([fx, fy]), "flange_yaw_rad": yaw})[:2] / step_m
        )
    return out


def bootstrap_actor(
    agent: TD3,
    sl_model: dict,
    glances: np.ndarray,
    step_bounds: tuple[float, float, float],
    steps: int = 300,
    seed: int = 0,
    prior: np.ndarray | None = None,
    residual: str = "sl_minus_prior",
) -> float:
    """Start the actor from a trained SL TCN (`model/tcn.py`'s record): its trunk and glance
    normalisation copied, its head fitted by least squares (Adam) on `glances` (B, K, 6), with
    a_{t-1} drawn uniformly, so that the executed action starts at SL's a = clip(-e~ / bounds).
    With a prior (eq. 4's pi_f on each glance, (B, 3) in the actor's scale) the head is the
    residual's: fitted to SL's action less the prior (`residual="sl_minus_prior"`, so that
    pi_f + pi_phi starts at SL and the prior is not counted twice), or to zero (`"zero"`: the
    prior acts alone at first). A head that sees its prior is fed it (so SL less the prior is
    a function of its inputs); one that does not can only fit the part of it that e~ tells.
    Returns the head's final mean squared error. step_bounds: (mm, mm, deg) of a = +-1."""
    import torch

    arrays = sl_model["arrays"]
    trunk = agent.actor.tcn
    trunk.load_state_dict(tcn_state(arrays))
    agent.set_normalisation(arrays["x_mean"], arrays["x_std"])
    with torch.no_grad():
        emb = trunk(agent._obs(glances))
    target = torch.as_tensor(sl_actions(sl_model, agent, glances, step_bounds))  # eq. (2)
    if prior is not None:
        residual_target = (
            torch.zeros_like(target)
            if residual == "zero"
            else target - torch.as_tensor(prior, dtype=target.dtype)
        )
        target = residual_target.clamp(-1.0, 1.0)
    seen = None if prior is None else torch.as_tensor(prior, dtype=torch.float32)
    gen = torch.Generator().manual_seed(int(seed))
    opt = torch.optim.Adam(agent.actor.head.parameters(), lr=1e-3)
    loss = torch.tensor(float("nan"))
    for _ in range(steps):
        prev = torch.rand((len(emb), 3), generator=gen) * 2 - 1
        out = agent.actor.from_embedding(emb, prev, seen)
        loss = ((out - target) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    agent.actor_target.load_state_dict(agent.actor.state_dict())
    return float(loss.detach())


def bootstrap_set(glances, n: int, seed: int):
    """The collected training glances the head is fitted on: pressed on the surface (contact,
    not in the hole), `n` of them drawn evenly over the objects (each object an equal share,
    drawn with the stage's seed; fewer where an object has fewer), in collection order."""
    pool = glances[glances["contact"] & ~glances["inserted"] & (glances["split"] == "train")]
    objects = list(dict.fromkeys(pool["object_name"]))
    rng = np.random.default_rng([int(seed), 11])
    where = {o: np.flatnonzero((pool["object_name"] == o).to_numpy()) for o in objects}
    # equal shares: n split evenly, or as many as the object with the fewest has
    share = min([max(1, n // max(1, len(objects)))] + [len(i) for i in where.values()])
    keep = []
    for obj in objects:
        keep.extend(rng.choice(where[obj], size=share, replace=False))
    return pool.iloc[sorted(keep)]


def _bootstrap(agent: TD3, sl: dict, glances, params, bounds, prior_record, step_m, seed) -> dict:
    """Fit the actor's head from SL (`bootstrap_actor`) and measure it on held-out glances:
    the executed first action's planar distance from SL's (mm), for every residual choice
    where the method has a prior, so the record says what the recipe's choice gave and what
    the other would have."""
    train = bootstrap_set(glances, params.bootstrap_glances, seed)
    held = glances[glances["contact"] & ~glances["inserted"] & (glances["split"] == "test")]
    prior = dfc_prior(prior_record) if prior_record else None
    p_train = prior_actions(prior, train, step_m) if prior else None
    p_held = prior_actions(prior, held, step_m) if prior is not None and len(held) else None
    x_train, scale = observations(train), np.asarray(bounds[:2])
    x_held = observations(held) if len(held) else None
    counts = train["object_name"].value_counts(sort=False)
    out: dict = {"bootstrap_objects": {str(k): int(v) for k, v in counts.items()}}
    head0 = {k: v.clone() for k, v in agent.actor.head.state_dict().items()}
    choices = [params.residual_bootstrap] if prior is None else [c for c in ("zero", "sl_minus_prior") if c != params.residual_bootstrap] + [params.residual_bootstrap]  # fmt: skip
    heldout = {}
    for choice in choices:  # the recipe's choice last: its weights stay
        agent.actor.head.load_state_dict(head0)  # each choice fitted from the same start
        mse = bootstrap_actor(agent, sl, x_train, bounds, seed=seed, prior=p_train, residual=choice)  # fmt: skip
        if x_held is not None:
            gap = executed_actions(agent, x_held, p_held) - sl_actions(sl, agent, x_held, bounds)
            heldout[choice if prior is not None else "bootstrapped"] = round(float(np.hypot(*(gap[:, :2] * scale).T).mean()), 3)  # fmt: skip
    out["bootstrap_mse"] = mse
    if heldout:
        out["bootstrap_heldout_gap_to_sl_mm"] = heldout
    return out


def training_objects(recipe) -> list[str]:
    """The scene's objects that are not collected for test only."""
    test = set(recipe.collect.test_objects)
    return [o for o in recipe.scene.objects if o not in test]


def training_env(recipe, objects: dict):
    """The glance environment over the recipe's training objects (`objects`: the loaded
    specs), as the train stage plays its RL episodes."""

    names = training_objects(recipe)
    scene = InsertionScene(recipe, {n: objects[n] for n in names})
    primitive = parts.GLANCES.get(recipe.glance.name).load()(recipe.glance.params)
    return GlanceInsertionEnv.around(scene, primitive, recipe, objects=names)


def fit_td3(glances, params: TD3ModelParams, session) -> dict:
    """Train the agent for `episodes` through the recipe's environment (seeded episodes, a
    checkpoint every `checkpoint_every`, continued from it on --resume); the record holds the
    actor's weights, the prior's K_p, and the learning curve (one row per episode)."""
    import time

    import torch

    # one thread: the batches are small and the simulation between updates runs on one core
    torch.set_num_threads(1)
    recipe = session.recipe
    sl = session.model(params.bootstrap) if params.bootstrap else None
    arch = (
        dict(sl["arch"])
        if sl
        else {"inputs": 6, "channels": params.channels, "blocks": params.blocks,
              "kernel_size": 3, "dropout": 0.0}
    )  # fmt: skip
    if params.method == "resrl" and params.residual_sees_prior:
        arch["prior_inputs"] = 3  # the head is fed pi_f's action (build_actor)
    k = recipe.glance.params.n_bins
    agent = TD3(params.td3, arch, (k, 6), seed=recipe.seed + params.seed)
    objects = training_objects(recipe)
    for i, level in enumerate(params.curriculum.levels if params.curriculum else []):
        for pair in level.pairs:
            if not set(pair) <= set(objects):
                raise ValueError(
                    f"train.models: {session.label}: curriculum level {i + 1}'s pair {pair} "
                    f"names an object that is not trained on ({', '.join(objects)})"
                )
    env = training_env(recipe, session.objects)
    bounds = (m_to_mm(env.step_m), m_to_mm(env.step_m), rad_to_deg(env.step_rad))
    record: dict = {"method": params.method, "arch": arch, "actor_hidden": list(params.td3.actor_hidden),
                    "step_bounds": list(bounds), "objects": objects}  # fmt: skip
    if params.method == "resrl":
        gain = session.model(params.prior)
        record["prior"] = {
            "kp_mm_per_n": list(gain["kp_mm_per_n"]),
            "max_step_mm": params.prior_max_step_mm,
        }
    checkpoint = session.checkpoint(params)
    seed = recipe.seed + params.seed
    # environment workers where the stage has more than one core and a round more than one
    # episode; the numbers are the same either way
    workers = min(session.workers, params.rollout_batch)
    pool = None
    try:
        if sl and not checkpoint.exists():
            record |= _bootstrap(agent, sl, glances, params, bounds, record.get("prior"), env.step_m, seed)  # fmt: skip
        if workers > 1:
            setup = rollout_setup(recipe, session.objects, agent, arch, record.get("prior"), seed)
            pool = RolloutPool(setup, workers)
        prior = dfc_prior(record["prior"]) if "prior" in record else None
        trainer = RLTrainer(env, agent, params, seed, prior, checkpoint, pool=pool)
        t0 = time.perf_counter()
        log = trainer.run(on_episode=lambda row: session.progress(row, params.episodes))
        record["train_wall_s"] = round(time.perf_counter() - t0, 1)
        record["env_workers"] = workers
    finally:
        env.close()
        if pool is not None:
            pool.close()
    record["log"] = log
    record["success_rate_last_30"] = float(np.mean([r["success"] for r in log[-30:]]))
    if params.curriculum and log:
        levels = [int(r["level"]) for r in log]
        record["curriculum_levels"] = {
            "reached": max(levels),
            "of": len(params.curriculum.levels),
            "episodes_per_level": {str(v): levels.count(v) for v in sorted(set(levels))},
        }
    record["arrays"] = {
        f"actor.{n}": v.detach().numpy() for n, v in agent.actor.state_dict().items()
    }
    record["arrays"] |= {"x_mean": agent.obs_mean, "x_std": agent.obs_std}
    return record
