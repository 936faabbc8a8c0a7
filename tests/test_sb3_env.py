"""`insertctl/GlanceInsertion-v0` as a standard RL target: a Stable-Baselines3 agent trains on
it unchanged, and gymnasium's AsyncVectorEnv runs the same episodes as single environments."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from insertctl.envs import ENV_ID
from tests.conftest import assert_sb3_trains_unchanged

# cheap glances and grasps: what is tested is the interface, not the physics
FAST = (
    "collect.episodes_per_object=1",
    "episode.max_glances=3",
    "glance.params.finger_period_s=0.2",
    "glance.params.pushdown_hold_s=0.1",
    "scene.hand.params.close_s=0.2",
    "scene.hand.params.settle_s=0.2",
)


def make(object_name="cuboid"):
    return gymnasium.make("insertctl.envs:" + ENV_ID, object_name=object_name, overrides=FAST)


@pytest.mark.slow  # 200 glances: about half a minute
def test_an_sb3_td3_agent_trains_on_the_environment_unchanged():
    assert_sb3_trains_unchanged(
        "TD3", make(), 200, learning_starts=60, policy_kwargs={"net_arch": [64, 64]}
    )


def test_async_vector_env_gives_the_same_episodes_as_single_envs():
    seeds = [11, 12]
    actions = np.array(
        [[[0.3, -0.2, 0.1], [-0.1, 0.4, -0.2]], [[0.0, 0.1, 0.0], [0.2, -0.3, 0.1]]],
        dtype=np.float32,
    )  # (step, env, 3)
    vec = gymnasium.vector.AsyncVectorEnv([make, make])
    try:
        obs, _ = vec.reset(seed=seeds)
        vec_obs, vec_rewards, vec_done = [obs], [], []
        for a in actions:
            obs, reward, terminated, truncated, _ = vec.step(a)
            vec_obs.append(obs)
            vec_rewards.append(reward)
            vec_done.append(terminated | truncated)
    finally:
        vec.close()
    for i, seed in enumerate(seeds):
        env = make()
        try:
            obs, _ = env.reset(seed=seed)
            np.testing.assert_array_equal(obs, vec_obs[0][i])
            for t, a in enumerate(actions):
                obs, reward, terminated, truncated, _ = env.step(a[i])
                np.testing.assert_array_equal(obs, vec_obs[t + 1][i])
                assert reward == vec_rewards[t][i]
                if terminated or truncated:
                    assert vec_done[t][i]
                    break  # the vector env resets this one on its next step
        finally:
            env.close()
