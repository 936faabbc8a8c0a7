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
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from insertctl.model.curriculum import Curriculum, CurriculumParams
from insertctl.model.td3 import TD3, TD3Params


class RLTrainParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    method: Literal["rl", "resrl"] = Field("resrl", description="rl: pi_phi alone; resrl: eq. (4).")
    episodes: int = Field(320, ge=1, le=100_000, description="Training episodes (the paper: 320).")
    frozen_episodes: int = Field(
        30, ge=0, description="The actor is frozen while the critics learn (the paper: 30)."
    )
    checkpoint_every: int = Field(10, ge=1, description="Episodes between checkpoints.")
    td3: TD3Params = Field(default_factory=TD3Params, description="The agent's settings.")
    curriculum: CurriculumParams | None = Field(
        None, description="Object-hole levels, easy to hard (None: objects drawn at random)."
    )


def _save_atomic(path: Path, state: dict) -> None:
    import torch

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        torch.save(state, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class RLTrainer:
    """Plays training episodes through a `GlanceInsertionEnv` and updates a TD3 agent."""

    def __init__(
        self,
        env,
        agent: TD3,
        params: RLTrainParams,
        seed: int,
        prior: Callable | None = None,
        checkpoint: Path | None = None,
    ) -> None:
        if params.method == "resrl" and prior is None:
            raise ValueError("resrl needs the DFC prior pi_f")
        self.env, self.agent, self.p, self.seed = env, agent, params, int(seed)
        self.prior = prior if params.method == "resrl" else None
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
        }

    def _load(self, path: Path) -> None:
        import torch

        state = torch.load(path, weights_only=False)
        if (state["seed"], state["method"]) != (self.seed, self.p.method):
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

    # ---- episodes ------------------------------------------------------------------------
    def _draw(self, rng: np.random.Generator) -> tuple[str, str]:
        if self.curriculum is not None:
            return self.curriculum.draw(rng)
        objects = self.env.objects
        name = objects[int(rng.integers(len(objects)))]
        return name, name

    def _action(self, glance, a_rl: np.ndarray) -> np.ndarray:
        """The executed action in [-1, 1]^3: pi_phi's, plus pi_f's on position (eq. 4)."""
        a = a_rl.astype(np.float64)
        if self.prior is not None:
            dx, dy = self.prior(glance)[:2]
            a[0] += dx / self.env.step_m
            a[1] += dy / self.env.step_m
        return np.clip(a, -1.0, 1.0)

    def play(self, explore: bool = True, learn: bool = True) -> dict:
        """One training episode (the next one's seed); returns its log row."""
        from insertctl.episodes.episode import sample_error

        env, agent, i = self.env, self.agent, self.episode
        agent.frozen = i < self.p.frozen_episodes
        rng = np.random.default_rng([self.seed, i])
        obj, hole = self._draw(rng)
        error = sample_error(rng, env.recipe.uncertainty)
        run_rng = np.random.default_rng([self.seed, i, 1])
        _, info = env.begin(obj, error, run_rng, hole=None if hole == obj else hole)
        prev = np.zeros(3, np.float32)
        ret, done, losses = 0.0, False, []
        while not done:
            glance = env.episode.glance
            obs = np.asarray(glance.encoded, np.float32)
            a_rl = agent.act(obs, prev, explore=explore)
            a = self._action(glance, a_rl)
            _, reward, terminated, truncated, next_info = env.step(a)
            done = terminated or truncated
            ret += reward
            if learn:
                agent.store(
                    obs=obs, prev_action=prev, action=a_rl, reward=reward,
                    next_obs=np.asarray(env.episode.glance.encoded, np.float32),
                    next_prev_action=a, error=info["error"], next_error=next_info["error"],
                    done=float(terminated),
                )  # fmt: skip
                for _ in range(self.p.td3.updates_per_step):
                    out = agent.update()
                    if out is not None:
                        losses.append(out["critic_loss"])
            prev, info = a.astype(np.float32), next_info
        success = env.episode.outcome == "success"
        row = {
            "episode": i,
            "object_name": obj,
            "hole": hole,
            "level": self.curriculum.level + 1 if self.curriculum else 0,
            "frozen": agent.frozen,
            "outcome": env.episode.outcome,
            "success": success,
            "return": round(float(ret), 6),
            "n_glances": int(env.episode.n_glances),
            "critic_loss": float(np.mean(losses)) if losses else None,
        }
        if self.curriculum is not None and learn:
            self.curriculum.record(success)
        self.episode += 1
        return row

    def run(self, on_episode: Callable[[dict], None] | None = None) -> list[dict]:
        """Train to `episodes`, from the checkpoint where there is one; a checkpoint every
        `checkpoint_every` episodes and at the end."""
        while self.episode < self.p.episodes:
            row = self.play()
            self.log.append(row)
            if on_episode is not None:
                on_episode(row)
            if self.episode % self.p.checkpoint_every == 0 or self.episode == self.p.episodes:
                self.save()
        return self.log


def bootstrap_actor(
    agent: TD3,
    sl_model: dict,
    glances: np.ndarray,
    step_bounds: tuple[float, float, float],
    steps: int = 300,
    seed: int = 0,
) -> float:
    """Start the actor from a trained SL TCN (`model/tcn.py`'s record): its trunk and glance
    normalisation copied, its head fitted by least squares (Adam) to the SL action
    a = clip(-e~ * y_half / bounds) on `glances` (B, K, 6), with a_{t-1} drawn uniformly.
    Returns the head's final mean squared error. step_bounds: (mm, mm, deg) of a = +-1."""
    import torch

    arrays = sl_model["arrays"]
    state = {
        k: torch.from_numpy(np.asarray(v))
        for k, v in arrays.items()
        if k not in ("x_mean", "x_std", "y_mid", "y_half")
    }
    trunk = agent.actor.tcn
    missing = trunk.load_state_dict(state, strict=True)
    del missing
    agent.set_normalisation(arrays["x_mean"], arrays["x_std"])
    with torch.no_grad():
        emb = trunk(agent._obs(glances))
    y_mid = torch.as_tensor(np.asarray(arrays["y_mid"], np.float32))
    y_half = torch.as_tensor(np.asarray(arrays["y_half"], np.float32))
    bounds = torch.as_tensor(np.asarray(step_bounds, np.float32))
    target = (-(emb * y_half + y_mid) / bounds).clamp(-1.0, 1.0)  # eq. (2), scaled
    gen = torch.Generator().manual_seed(int(seed))
    opt = torch.optim.Adam(agent.actor.head.parameters(), lr=1e-3)
    loss = torch.tensor(float("nan"))
    for _ in range(steps):
        prev = torch.rand((len(emb), 3), generator=gen) * 2 - 1
        out = agent.actor.head(torch.cat([emb, prev], dim=1))
        loss = ((out - target) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    agent.actor_target.load_state_dict(agent.actor.state_dict())
    return float(loss.detach())
