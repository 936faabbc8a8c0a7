"""RL training episodes on the glance environment: resume from a checkpoint, the frozen
actor, eq. (4)'s residual action, the SL bootstrap (compliant-hand paper III-H, IV-C)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from insertctl.model.td3 import TD3, TD3Params  # noqa: E402
from insertctl.training.rl import (  # noqa: E402
    RLTrainer,
    RLTrainParams,
    Rollout,
    RolloutPool,
    bootstrap_actor,
    rollout_setup,
)
from tests.test_sb3_env import FAST  # noqa: E402

ARCH = {"inputs": 6, "channels": 8, "blocks": 2, "kernel_size": 3, "dropout": 0.0}


@pytest.fixture(scope="module")
def env():
    from insertctl.envs.glance_insertion import GlanceInsertionEnv

    overrides = (*FAST, "scene.objects=[cuboid, cylinder]", "collect.test_objects=[]")
    e = GlanceInsertionEnv(overrides=(*overrides, "eval.objects=[cuboid, cylinder]"))
    yield e
    e.close()


def trainer(env, tmp_path, episodes, frozen=0, name="ckpt.pt", seed=4, agent_seed=4, pool=None):
    params = RLTrainParams(
        method="rl", episodes=episodes, frozen_episodes=frozen, checkpoint_every=2,
        rollout_batch=2, td3=TD3Params(batch_size=4, warmup_transitions=4, updates_per_step=2),
    )  # fmt: skip
    k = env.recipe.glance.params.n_bins
    agent = TD3(params.td3, ARCH, (k, 6), seed=agent_seed)
    return RLTrainer(env, agent, params, seed=seed, checkpoint=tmp_path / name, pool=pool)


def test_training_resumed_from_its_checkpoint_plays_the_same_episodes(env, tmp_path):
    straight = trainer(env, tmp_path, 4, name="a.pt").run()
    assert [r["episode"] for r in straight] == [0, 1, 2, 3]
    assert set(r["object_name"] for r in straight) <= {"cuboid", "cylinder"}
    first = trainer(env, tmp_path, 2, name="b.pt")
    first.run()  # "killed" after its checkpoint at episode 2
    # a fresh agent (other weights and generators): the checkpoint's state replaces it all
    resumed = trainer(env, tmp_path, 4, name="b.pt", agent_seed=99)
    assert resumed.episode == 2
    rows = resumed.run()
    assert rows == straight
    with pytest.raises(ValueError, match="a checkpoint of another run"):
        trainer(env, tmp_path, 4, name="b.pt", seed=5)


def test_environment_workers_give_the_numbers_of_one_process(env, tmp_path):
    """Two worker processes play each round's episodes with the learner's weights of that
    round; the log and the trained actor are those of training in one process."""
    alone = trainer(env, tmp_path, 4, name="alone.pt")
    rows = alone.run()
    objects = {n: env.loaded.objects[n] for n in env.loaded.recipe.scene.objects}
    agent = trainer(env, tmp_path, 4).agent
    setup = rollout_setup(env.recipe, objects, agent, ARCH, None, seed=4)
    with RolloutPool(setup, workers=2) as pool:
        shared = trainer(env, tmp_path, 4, name="shared.pt", pool=pool)
        assert shared.run() == rows
    assert max(r["n_glances"] for r in rows) > 1  # the actor's own steps, not first glances
    for k, v in alone.agent.actor.state_dict().items():
        assert torch.equal(shared.agent.actor.state_dict()[k], v), k


def test_the_actor_stays_frozen_for_the_first_episodes(env, tmp_path):
    t = trainer(env, tmp_path, 2, frozen=2)
    actor0 = {k: v.clone() for k, v in t.agent.actor.state_dict().items()}
    t.run()
    assert all(r["frozen"] for r in t.log)
    assert all(torch.equal(v, actor0[k]) for k, v in t.agent.actor.state_dict().items())
    assert t.agent.critic_updates > 0
    t.p = t.p.model_copy(update={"episodes": 4})
    t.run()
    assert not any(r["frozen"] for r in t.log[2:])
    assert not all(torch.equal(v, actor0[k]) for k, v in t.agent.actor.state_dict().items())


def test_resrl_adds_the_dfc_prior_on_position_only():
    params = RLTrainParams(method="resrl", episodes=1)
    stub_env = SimpleNamespace(step_m=0.015, objects=["cuboid"])
    prior = lambda glance: np.array([0.003, -0.0015, 0.2])  # noqa: E731  (dx, dy m; yaw ignored)
    t = Rollout(stub_env, None, seed=0, prior=prior)
    info = {"pushdown_force_n": np.zeros(2), "flange_yaw_rad": 0.0}  # a glance's
    a = t._action(info, np.array([0.1, 0.2, 0.3], np.float32))
    np.testing.assert_allclose(a, [0.1 + 0.2, 0.2 - 0.1, 0.3], atol=1e-6)
    assert np.all(t._action(info, np.array([0.95, -0.95, 1.0], np.float32)) <= 1.0)
    np.testing.assert_array_equal(t._prior({"outcome": "success"}), 0.0)  # no glance: none
    with pytest.raises(ValueError, match="resrl needs the DFC prior"):
        RLTrainer(stub_env, SimpleNamespace(), params, seed=0)


def _sl_and_agent():
    """An untrained localisation TCN as SL's model record, its TCN, and a fresh agent."""
    from insertctl.model.tcn import build_tcn

    torch.manual_seed(0)
    sl = build_tcn(dict(ARCH, outputs=3, task="localisation"))
    arrays = {k: v.numpy() for k, v in sl.state_dict().items()}
    arrays |= {"x_mean": np.zeros(6), "x_std": np.ones(6), "y_mid": np.zeros(3),
               "y_half": np.array([15.0, 15.0, 12.0])}  # fmt: skip
    return {"arrays": arrays}, sl, TD3(TD3Params(), ARCH, (20, 6), seed=1)


def test_the_actor_starts_from_the_sl_model():
    record, sl, agent = _sl_and_agent()
    arrays = record["arrays"]
    glances = np.random.default_rng(2).normal(size=(128, 20, 6)).astype(np.float32)
    mse = bootstrap_actor(agent, {"arrays": arrays}, glances, (15.0, 15.0, 12.0), steps=300)
    for k, v in sl.state_dict().items():
        assert torch.equal(agent.actor.tcn.state_dict()[k], v)
    assert mse < 0.01
    with torch.no_grad():  # a = -e~ (the SL step, scaled): the actor acts as eq. (2)
        e = sl(torch.from_numpy(glances[:8]))
        expected = -e * torch.tensor([15.0, 15.0, 12.0]) / torch.tensor([15.0, 15.0, 12.0])
    acts = np.stack([agent.act(g, np.zeros(3), explore=False) for g in glances[:8]])
    np.testing.assert_allclose(acts, expected.clamp(-1, 1).numpy(), atol=0.2)


@pytest.mark.parametrize("residual", ["sl_minus_prior", "zero"])
def test_the_residual_bootstrap_does_not_count_the_prior_twice(residual):
    """eq. (4): ResRL executes pi_f + pi_phi. Bootstrapped with sl_minus_prior it starts at
    SL's action on held-out glances, within the fit's error (not at SL + pi_f); with zero the
    prior acts alone. RL (no prior) starts at SL too."""
    from insertctl.training.rl import executed_actions, sl_actions

    sl, _, agent = _sl_and_agent()
    bounds = (15.0, 15.0, 12.0)
    rng = np.random.default_rng(2)
    train, held = (rng.normal(size=(n, 20, 6)).astype(np.float32) for n in (256, 64))

    def prior(glances):  # a DFC-like prior: a share of the way, on position only
        a = sl_actions(sl, agent, glances, bounds) * np.array([0.5, 0.5, 0.0])
        return a

    bootstrap_actor(agent, sl, train, bounds, steps=400)  # loads SL's trunk for `prior`
    mse = bootstrap_actor(agent, sl, train, bounds, steps=400, prior=prior(train), residual=residual)  # fmt: skip
    assert mse < 0.01
    executed = executed_actions(agent, held, prior(held))
    target = sl_actions(sl, agent, held, bounds) if residual == "sl_minus_prior" else prior(held)
    np.testing.assert_allclose(executed, target, atol=0.15)
    twice = np.clip(sl_actions(sl, agent, held, bounds) + prior(held), -1, 1)
    if residual == "sl_minus_prior":
        assert np.abs(executed - target).mean() < 0.5 * np.abs(twice - target).mean()
    rl = _sl_and_agent()[2]
    bootstrap_actor(rl, sl, train, bounds, steps=400)
    np.testing.assert_allclose(executed_actions(rl, held, None), sl_actions(sl, rl, held, bounds), atol=0.15)  # fmt: skip


@pytest.mark.parametrize("sees_prior", [True, False])
def test_a_residual_that_sees_its_prior_starts_at_sl_whatever_the_prior_reads(sees_prior):
    """DFC's pi_f reads the glance's push-down force, which SL's estimate e~ does not carry.
    A head fed e~ and a_{t-1} alone cannot fit SL less such a prior, so the bootstrapped
    ResRL starts off SL's action; one also fed pi_f's action (`prior_inputs`) starts at SL
    within the fit's error."""
    from insertctl.training.rl import executed_actions, sl_actions

    sl = _sl_and_agent()[0]
    arch = dict(ARCH, prior_inputs=3) if sees_prior else ARCH
    agent = TD3(TD3Params(), arch, (20, 6), seed=1)
    bounds = (15.0, 15.0, 12.0)
    rng = np.random.default_rng(2)
    train, held = (rng.normal(size=(n, 20, 6)).astype(np.float32) for n in (256, 64))

    def prior(glances):  # on position, from a force channel's mean: none of it in e~
        out = np.zeros((len(glances), 3))
        out[:, :2] = 0.5 * np.tanh(3.0 * glances[:, :, 3:5].mean(axis=1))
        return out

    bootstrap_actor(agent, sl, train, bounds, steps=600, prior=prior(train))
    gap = np.abs(executed_actions(agent, held, prior(held)) - sl_actions(sl, agent, held, bounds))
    if sees_prior:
        assert gap[:, :2].mean() < 0.05
    else:
        assert gap[:, :2].mean() > 0.1  # the fault the prior's input removes


def test_the_bootstrap_glances_hold_every_training_object_in_equal_share():
    import pandas as pd

    from insertctl.training.rl import bootstrap_set

    objects = ["cylinder", "hex_prism", "cuboid"]
    glances = pd.DataFrame({
        "object_name": np.repeat(objects, 200),  # collected object by object
        "contact": True, "inserted": np.tile([False] * 9 + [True], 60),
        "split": np.tile(["train"] * 150 + ["test"] * 50, 3),
    })  # fmt: skip
    chosen = bootstrap_set(glances, 90, seed=3)
    assert chosen["object_name"].value_counts().to_dict() == dict.fromkeys(objects, 30)
    assert (chosen["split"] == "train").all() and not chosen["inserted"].any()
    assert list(chosen.index) == sorted(chosen.index)
    assert chosen.index.equals(bootstrap_set(glances, 90, seed=3).index)  # the stage's seed
    assert not chosen.index.equals(bootstrap_set(glances, 90, seed=4).index)


def test_training_progress_shows_episode_success_level_and_time_left(capsys):
    from insertctl.stages import TrainSession

    ctx = SimpleNamespace(quiet=False, recipe=None, loaded=SimpleNamespace(objects={}))
    session = TrainSession(ctx, "resrl_cl_policy", {})
    for i in range(20):
        session.progress({"episode": i, "success": i % 2 == 0, "level": 3}, total=40)
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2  # every 10 episodes
    assert lines[1].startswith(
        "train resrl_cl_policy: episode 20/40, success 50 % over the last 10, level 3"
    )
    assert "s left" in lines[1]


def test_an_episode_whose_first_glance_exploded_ends_at_once():
    """The environment reports it (outcome invalid, from `reset`); nothing is stored. The
    trainer sees the environment's `reset` and `step` alone."""

    class Exploded:
        objects = ["cuboid"]
        step_m = 0.015
        recipe = SimpleNamespace(
            uncertainty=SimpleNamespace(x_range_mm=15, y_range_mm=15, yaw_deg=12, roll_pitch_deg=0),
            glance=SimpleNamespace(params=SimpleNamespace(n_bins=20)),
        )

        def reset(self, *, seed=None, options=None):
            assert set(options) == {"object_name", "hole", "error", "run_seed"}
            info = {"error": np.zeros(3), "outcome": "invalid", "n_glances": 1}
            return np.zeros(20 * 6 + 3, np.float32), info

        def step(self, action):  # pragma: no cover - must not be reached
            raise AssertionError("stepped an ended episode")

    params = RLTrainParams(method="rl", episodes=1, frozen_episodes=0)
    agent = TD3(params.td3, ARCH, (20, 6), seed=0)
    row = RLTrainer(Exploded(), agent, params, seed=0).train_round()[0]
    assert row["outcome"] == "invalid" and not row["success"] and len(agent.buffer) == 0


def test_a_residual_that_sees_its_prior_learns_on_the_executed_action():
    """With prior_inputs the critics score clip(a + prior) (the executed action, stored as
    the next step's a_{t-1}), the actor's loss goes through it, and the actor takes pi_f's
    action as an input; a replay state saved before the prior fields loads with them zero."""
    rng = np.random.default_rng(0)
    p = TD3Params(batch_size=8, warmup_transitions=8, policy_delay=1)
    agent = TD3(p, dict(ARCH, prior_inputs=3), (20, 6), seed=1)
    assert agent.sees_prior and agent.actor.head[0].in_features == 9
    for _ in range(16):
        obs, prior = rng.normal(size=(20, 6)).astype(np.float32), np.zeros(3, np.float32)
        prior[:2] = rng.uniform(-0.5, 0.5, 2)
        a = agent.act(obs, np.zeros(3), explore=True, prior=prior)
        agent.store(obs=obs, prev_action=np.zeros(3, np.float32), action=a, reward=-1.0,
                    next_obs=obs, next_prev_action=np.clip(a + prior, -1, 1).astype(np.float32),
                    error=np.ones(3, np.float32), next_error=np.ones(3, np.float32), done=0.0,
                    prior=prior, next_prior=prior)  # fmt: skip
    head0 = agent.actor.head[0].weight.detach().clone()
    out = agent.update()
    assert out is not None and "actor_loss" in out
    # the prior's input weights learn: the head is fed it
    assert not torch.equal(agent.actor.head[0].weight[:, 6:], head0[:, 6:])
    state = agent.buffer.state_dict()
    for k in ("prior", "next_prior"):
        del state["data"][k]
    agent.buffer.load_state_dict(state)
    assert not agent.buffer.data["prior"].any()
