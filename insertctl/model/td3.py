"""TD3 (Fujimoto et al., 2018) with prioritized replay and the compliant-hand paper's networks
(Sec. III-G, III-H, IV-A "RL policy").

Actor pi_phi(o_t, a_{t-1}): the SL model's TCN (`model/tcn.py`) maps the encoded glance o_t to
a 3-unit embedding e~_t (tanh), concatenated with the previous action a_{t-1}; two FC layers of
256 (ReLU) and a 3-unit tanh output give the action in [-1, 1]^3, which the controller scales
to the recipe's step bounds. (The paper: "2 FC layers with 256 neurons each followed by a Tanh
activation"; the ReLU between them is this module's reading.)

Critic Q(e_t, a_t), asymmetric (the paper, after Pinto et al.): an FC net of 128, 128 and 64
fed the true planar error e_t = (x, y, theta) from the environment's `info` (scaled by the
drift bounds) and the action, never the glance. Twin critics, as TD3:

    a'  = clip(pi'(o_{t+1}, a_t) + clip(N(0, sigma), -c, c), -1, 1)    target smoothing
    y   = r_t + gamma (1 - done) min_i Q'_i(e_{t+1}, a')               clipped double Q
    L_i = mean_j w_j (Q_i(e_t, a_t) - y)^2                             IS-weighted (PER)
    p_j = |Q_1(e_t, a_t) - y|                                          new priorities

and every `policy_delay` critic updates the actor ascends Q_1(e_t, pi(o_t, a_{t-1})) and the
targets move by Polyak averaging, theta' <- tau theta + (1 - tau) theta'. While `frozen` (the
paper's first 30 training episodes) only the critics learn.

Every random draw goes through generators the agent owns (numpy for exploration, torch for the
target noise and initial weights), saved in `state_dict`, so that a checkpoint round-trip
continues with the same numbers.
"""

from __future__ import annotations

import copy

import numpy as np

from insertctl.model.params import TD3Params
from insertctl.model.replay import PrioritizedReplay
from insertctl.model.tcn import build_tcn


def _torch():
    import torch
    from torch import nn

    return torch, nn


def _mlp(nn, sizes: list[int], out_act=None):
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    if out_act is not None:
        layers.append(out_act)
    return nn.Sequential(*layers)


def build_actor(tcn_arch: dict, hidden: tuple[int, ...], action_dim: int = 3):
    """pi_phi: TCN(o_t) -> e~_t (3, tanh); [e~_t, a_{t-1}] -> FC ... -> tanh -> a_t. With
    `tcn_arch["prior_inputs"]` (a residual that sees its prior) the head also takes pi_f's
    action on the glance, [e~_t, a_{t-1}, a_f]; an actor without them ignores `prior`."""

    torch, nn = _torch()
    prior_inputs = int(tcn_arch.get("prior_inputs", 0))
    # no dropout: TD3's targets, and a checkpoint's next actions, need a deterministic actor
    arch = {k: v for k, v in tcn_arch.items() if k != "prior_inputs"}
    arch |= {"outputs": 3, "task": "localisation", "dropout": 0.0}

    class Actor(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.prior_inputs = prior_inputs
            self.tcn = build_tcn(arch)
            self.head = _mlp(nn, [3 + action_dim + prior_inputs, *hidden, action_dim], nn.Tanh())

        def embed(self, obs):
            return self.tcn(obs)

        def from_embedding(self, emb, prev_action, prior=None):
            parts = [emb, prev_action]
            if self.prior_inputs:
                parts.append(torch.zeros_like(prev_action) if prior is None else prior)
            return self.head(torch.cat(parts, dim=1))

        def forward(self, obs, prev_action, prior=None):
            return self.from_embedding(self.tcn(obs), prev_action, prior)

    return Actor()


def build_critic(hidden: tuple[int, ...], error_dim: int = 3, action_dim: int = 3):
    _, nn = _torch()
    return _mlp(nn, [error_dim + action_dim, *hidden, 1])


def act(actor, obs_mean, obs_std, obs, prev_action, noise: float, rng, prior=None) -> np.ndarray:
    """pi_phi(o_t, a_{t-1}[, a_f]) for one glance, plus N(0, noise^2) from `rng`, clipped to
    [-1, 1]; `prior`, pi_f's action (3,), where the actor sees it."""
    torch, _ = _torch()
    x = torch.from_numpy((np.asarray(obs, np.float32) - obs_mean) / obs_std)[None]
    p = None if prior is None else torch.as_tensor(prior, dtype=torch.float32)[None]
    with torch.no_grad():
        a = actor(x, torch.as_tensor(prev_action, dtype=torch.float32)[None], p)[0].numpy()
    if noise > 0:
        a = a + rng.normal(0.0, noise, size=a.shape)
    return np.clip(a, -1.0, 1.0).astype(np.float32)


class Policy:
    """The actor alone, acting with exploration noise: what an environment worker holds (no
    critics, no replay), its weights set from the learner's before each round of episodes."""

    def __init__(self, actor, noise: float, obs_mean: np.ndarray, obs_std: np.ndarray) -> None:
        self.actor, self.noise = actor, float(noise)
        self.obs_mean, self.obs_std = obs_mean, obs_std

    @classmethod
    def build(cls, tcn_arch: dict, hidden: tuple[int, ...], noise: float) -> Policy:
        """A fresh actor of the agent's architecture, to be `load`ed."""
        actor = build_actor(tcn_arch, hidden).requires_grad_(False)
        inputs = tcn_arch.get("inputs", 6)
        return cls(actor, noise, np.zeros(inputs, np.float32), np.ones(inputs, np.float32))

    @classmethod
    def of(cls, agent: TD3) -> Policy:
        """The agent's own actor (shared, not copied), for play in the learner's process."""
        return cls(agent.actor, agent.p.exploration_noise, agent.obs_mean, agent.obs_std)

    def load(self, weights: dict) -> None:
        """From `weights()`: the actor's arrays and the glance normalisation."""
        torch, _ = _torch()
        state = {k: torch.from_numpy(v) for k, v in weights["actor"].items()}
        self.actor.load_state_dict(state)
        self.obs_mean, self.obs_std = weights["obs_mean"], weights["obs_std"]

    def act(self, obs, prev_action, rng, explore: bool = True, prior=None) -> np.ndarray:
        noise = self.noise if explore else 0.0
        return act(self.actor, self.obs_mean, self.obs_std, obs, prev_action, noise, rng, prior)


def weights(agent: TD3) -> dict:
    """The agent's acting state as plain arrays, for `Policy.load` in another process."""
    return {
        "actor": {k: v.detach().numpy().copy() for k, v in agent.actor.state_dict().items()},
        "obs_mean": agent.obs_mean,
        "obs_std": agent.obs_std,
    }


class TD3:
    """The agent: act, store, update, checkpoint."""

    def __init__(
        self, params: TD3Params, tcn_arch: dict, obs_shape: tuple[int, int], seed: int
    ) -> None:
        torch, _ = _torch()
        self.p = params
        self.gen = torch.Generator().manual_seed(int(seed))
        self.rng = np.random.default_rng([int(seed), 1])
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(seed))
            self.actor = build_actor(tcn_arch, params.actor_hidden)
            self.critics = torch.nn.ModuleList(
                [build_critic(params.critic_hidden) for _ in range(2)]
            )
        # a residual that sees its prior: the head takes pi_f's action, the critics score the
        # executed action clip(pi_f + pi_phi) (without it, the residual's own)
        self.sees_prior = bool(self.actor.prior_inputs)
        self.actor_target = copy.deepcopy(self.actor)
        self.critic_targets = copy.deepcopy(self.critics)
        for net in (self.actor_target, self.critic_targets):
            net.requires_grad_(False)
        trained = self.actor.parameters() if params.train_trunk else self.actor.head.parameters()
        self.actor_opt = torch.optim.Adam(trained, lr=params.actor_lr)
        self.critic_opt = torch.optim.Adam(self.critics.parameters(), lr=params.critic_lr)
        self.obs_mean = np.zeros(obs_shape[1], np.float32)  # set by `set_normalisation`
        self.obs_std = np.ones(obs_shape[1], np.float32)
        self.error_scale = np.asarray(params.error_scale, np.float32)
        self.buffer = PrioritizedReplay(
            params.buffer_size,
            {
                "obs": obs_shape,
                "prev_action": (3,),
                "action": (3,),
                "reward": (),
                "next_obs": obs_shape,
                "emb": (3,),  # e~_t and e~_{t+1} of the trunk (when it stays fixed)
                "next_emb": (3,),
                "next_prev_action": (3,),
                "prior": (3,),  # pi_f's action on o_t and on o_{t+1} (zero without a prior)
                "next_prior": (3,),
                "error": (3,),
                "next_error": (3,),
                "done": (),
            },
            alpha=params.per_alpha,
            beta0=params.per_beta0,
            beta_steps=params.per_beta_steps,
        )
        self.frozen = False
        self.critic_updates = 0
        self.actor_updates = 0

    # ---- inputs --------------------------------------------------------------------------
    def set_normalisation(self, mean, std) -> None:
        """The glance standardisation of the SL model the actor starts from."""
        self.obs_mean = np.asarray(mean, np.float32)
        self.obs_std = np.asarray(std, np.float32)

    def _obs(self, obs: np.ndarray):
        torch, _ = _torch()
        return torch.from_numpy((np.asarray(obs, np.float32) - self.obs_mean) / self.obs_std)

    def _err(self, err: np.ndarray):
        torch, _ = _torch()
        return torch.from_numpy(np.asarray(err, np.float32) / self.error_scale)

    # ---- acting --------------------------------------------------------------------------
    def act(
        self, obs: np.ndarray, prev_action: np.ndarray, explore: bool, rng=None, prior=None
    ) -> np.ndarray:
        """a_t in [-1, 1]^3 for one glance (K, 6) and a_{t-1} (and pi_f's action where the
        actor sees it); Gaussian noise while exploring (from `rng`, default the agent's own)."""
        noise = self.p.exploration_noise if explore else 0.0
        return act(self.actor, self.obs_mean, self.obs_std, obs, prev_action, noise,
                   self.rng if rng is None else rng, prior)  # fmt: skip

    def store(self, **transition) -> None:
        """One transition (obs, prev_action, action, reward, next_obs, next_prev_action,
        error, next_error, done; prior and next_prior, pi_f's actions, where there is one)."""
        torch, _ = _torch()
        with torch.no_grad():
            pair = self._obs(np.stack([transition["obs"], transition["next_obs"]]))
            emb = self.actor.embed(pair).numpy()
        zero = np.zeros(3, np.float32)
        transition = {"prior": zero, "next_prior": zero} | transition
        self.buffer.add(**transition, emb=emb[0], next_emb=emb[1])

    def _actor(self, net, obs, emb, prev, prior=None):
        """pi(o, a_{t-1}[, a_f]), from the stored embedding where the trunk stays fixed."""
        if self.p.train_trunk:
            return net(obs, prev, prior)
        return net.from_embedding(emb, prev, prior)

    # ---- learning ------------------------------------------------------------------------
    def td_target(
        self, reward, next_obs, next_prev_action, next_error, done, next_emb=None, next_prior=None
    ):
        """y = r + gamma (1 - done) min_i Q'_i(e', clip(pi'(o', a_t) + clipped noise)), a_t the
        action executed at t (the actor's a_{t-1} input at t + 1); a residual that sees its
        prior adds pi_f's action on o' (and is fed it): Q' scores what would be executed."""
        torch, _ = _torch()
        with torch.no_grad():
            shape = next_prev_action.shape
            noise = torch.randn(shape, generator=self.gen) * self.p.policy_noise
            noise = noise.clamp(-self.p.noise_clip, self.p.noise_clip)
            if next_emb is None or self.p.train_trunk:
                target = self.actor_target(next_obs, next_prev_action, next_prior)
            else:
                target = self.actor_target.from_embedding(next_emb, next_prev_action, next_prior)
            next_action = (target + noise).clamp(-1.0, 1.0)
            if self.sees_prior:
                next_action = (next_action + next_prior).clamp(-1.0, 1.0)
            x = torch.cat([next_error, next_action], dim=1)
            q_next = torch.min(self.critic_targets[0](x), self.critic_targets[1](x))[:, 0]
            return reward + self.p.gamma * (1.0 - done) * q_next

    def update(self) -> dict[str, float] | None:
        """One TD3 step from a prioritized batch; None until the warm-up is reached."""
        torch, _ = _torch()
        if len(self.buffer) < max(self.p.warmup_transitions, 1):
            return None
        items, idx, weights = self.buffer.sample(self.p.batch_size, self.rng)
        obs, next_obs = self._obs(items["obs"]), self._obs(items["next_obs"])
        err, next_err = self._err(items["error"]), self._err(items["next_error"])
        prev_a = torch.from_numpy(items["prev_action"])
        a = torch.from_numpy(items["action"])
        next_prev = torch.from_numpy(items["next_prev_action"])
        r, done = torch.from_numpy(items["reward"]), torch.from_numpy(items["done"])
        w = torch.from_numpy(weights)
        emb, next_emb = torch.from_numpy(items["emb"]), torch.from_numpy(items["next_emb"])
        prior, next_prior = torch.from_numpy(items["prior"]), torch.from_numpy(items["next_prior"])
        y = self.td_target(r, next_obs, next_prev, next_err, done, next_emb, next_prior)
        # the critics score the action the actor chose, or, for a residual that sees its
        # prior, the one executed (a_t, stored as the next step's a_{t-1})
        x = torch.cat([err, next_prev if self.sees_prior else a], dim=1)
        q1, q2 = self.critics[0](x)[:, 0], self.critics[1](x)[:, 0]
        critic_loss = (w * (q1 - y) ** 2).mean() + (w * (q2 - y) ** 2).mean()
        self.critic_opt.zero_grad()
        critic_loss.backward()
        self.critic_opt.step()
        self.buffer.update_priorities(idx, (q1 - y).detach().numpy())
        self.critic_updates += 1
        out = {"critic_loss": float(critic_loss.detach()), "q": float(q1.detach().mean())}
        if self.critic_updates % self.p.policy_delay == 0:
            if not self.frozen:
                action = self._actor(self.actor, obs, emb, prev_a, prior)
                if self.sees_prior:
                    action = (action + prior).clamp(-1.0, 1.0)
                actor_loss = -self.critics[0](torch.cat([err, action], 1)).mean()
                self.actor_opt.zero_grad()
                actor_loss.backward()
                self.actor_opt.step()
                self.actor_updates += 1
                out["actor_loss"] = float(actor_loss.detach())
                self._polyak(self.actor, self.actor_target)
            self._polyak(self.critics, self.critic_targets)
        return out

    def _polyak(self, net, target) -> None:
        torch, _ = _torch()
        with torch.no_grad():
            for p, pt in zip(net.parameters(), target.parameters(), strict=True):
                pt.mul_(1.0 - self.p.tau).add_(p, alpha=self.p.tau)

    # ---- checkpoints ---------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Everything the next update and action depend on."""
        return {
            "actor": self.actor.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critics": self.critics.state_dict(),
            "critic_targets": self.critic_targets.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "buffer": self.buffer.state_dict(),
            "gen": self.gen.get_state(),
            "rng": self.rng.bit_generator.state,
            "obs_mean": self.obs_mean,
            "obs_std": self.obs_std,
            "frozen": self.frozen,
            "critic_updates": self.critic_updates,
            "actor_updates": self.actor_updates,
        }

    def load_state_dict(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.actor_target.load_state_dict(state["actor_target"])
        self.critics.load_state_dict(state["critics"])
        self.critic_targets.load_state_dict(state["critic_targets"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.buffer.load_state_dict(state["buffer"])
        self.gen.set_state(state["gen"])
        self.rng.bit_generator.state = state["rng"]
        self.set_normalisation(state["obs_mean"], state["obs_std"])
        self.frozen = bool(state["frozen"])
        self.critic_updates = int(state["critic_updates"])
        self.actor_updates = int(state["actor_updates"])
