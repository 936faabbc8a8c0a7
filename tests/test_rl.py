"""The residual-RL building blocks: prioritized replay, TD3, the curriculum (compliant-hand
paper, Sec. III-G..I)."""

from __future__ import annotations

import io

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from insertctl.model.curriculum import Curriculum, CurriculumParams  # noqa: E402
from insertctl.model.replay import PrioritizedReplay, SumTree  # noqa: E402
from insertctl.model.td3 import TD3, TD3Params  # noqa: E402

ARCH = {"inputs": 6, "channels": 8, "blocks": 2, "kernel_size": 3, "dropout": 0.1}
OBS = (20, 6)


# ---- sum-tree and PER ----------------------------------------------------------------------
def test_the_sum_tree_samples_in_proportion_to_priority():
    from scipy.stats import chisquare

    rng = np.random.default_rng(0)
    priorities = rng.uniform(0.1, 5.0, size=11)  # not a power of two: padded leaves stay empty
    tree = SumTree(len(priorities))
    tree.update(np.arange(len(priorities)), priorities)
    draws = tree.find(rng.random(40_000) * tree.total)
    counts = np.bincount(draws, minlength=len(priorities))
    expected = priorities / priorities.sum() * len(draws)
    assert chisquare(counts, expected).pvalue > 1e-3
    # the same draws are far from uniform: the check can fail
    assert chisquare(counts, np.full(len(priorities), len(draws) / len(priorities))).pvalue < 1e-6


def test_a_sum_tree_update_touches_one_leaf_and_its_ancestors_and_keeps_exact_sums():
    rng = np.random.default_rng(1)
    tree = SumTree(1000)
    values = rng.uniform(0, 1, 1000)
    tree.update(np.arange(1000), values)
    for _ in range(2000):  # many small rewrites: sums recomputed from children, no drift
        i = int(rng.integers(1000))
        values[i] = rng.uniform(0, 1)
        before = tree.sums.copy()
        tree.update(i, values[i])
        changed = np.flatnonzero(before != tree.sums)
        assert len(changed) <= tree.depth + 1  # the leaf and at most log2(n) ancestors
    assert tree.total == pytest.approx(values.sum(), rel=1e-12)
    assert tree.min == pytest.approx(values.min())


def test_is_weights_follow_the_per_formula_and_beta_anneals_to_one():
    buf = PrioritizedReplay(8, {"x": ()}, alpha=0.5, beta0=0.4, beta_steps=10)
    for i in range(5):
        buf.add(x=float(i))
    td = np.array([0.5, 1.0, 2.0, 4.0, 8.0])
    buf.update_priorities(np.arange(5), td)
    rng = np.random.default_rng(2)
    items, idx, w = buf.sample(4, rng)
    p = (td + buf.eps) ** 0.5
    prob = p / p.sum()
    expected = (5 * prob[idx]) ** -0.4 / (5 * prob.min()) ** -0.4
    np.testing.assert_allclose(w, expected, rtol=1e-5)
    np.testing.assert_array_equal(items["x"], idx.astype(np.float32))
    assert w.max() <= 1.0 + 1e-6
    for _ in range(20):
        buf.sample(4, rng)
    assert buf.beta == 1.0


def test_new_transitions_get_the_largest_priority_seen():
    buf = PrioritizedReplay(4, {"x": ()}, alpha=1.0)
    buf.add(x=0.0)
    buf.update_priorities([0], [3.0])
    buf.add(x=1.0)
    assert buf.tree[1] == pytest.approx(3.0 + buf.eps)


# ---- TD3 -----------------------------------------------------------------------------------
def agent(seed=0, **kw) -> TD3:
    params = TD3Params(batch_size=8, warmup_transitions=8, **kw)
    return TD3(params, ARCH, OBS, seed)


def fill(a: TD3, n: int = 32, seed: int = 3) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(n):
        a.store(
            obs=rng.normal(size=OBS), prev_action=rng.uniform(-1, 1, 3),
            action=rng.uniform(-1, 1, 3), reward=rng.normal(), next_obs=rng.normal(size=OBS),
            next_prev_action=rng.uniform(-1, 1, 3),
            error=rng.uniform(-15, 15, 3), next_error=rng.uniform(-15, 15, 3),
            done=float(rng.random() < 0.2),
        )  # fmt: skip


class Const(torch.nn.Module):
    def __init__(self, value):
        super().__init__()
        self.value = value

    def forward(self, *args):
        return torch.full((args[0].shape[0], 3), self.value)


class ActionSum(torch.nn.Module):
    """Q(e, a) = 1 + sum(a) (or a constant): a known target critic."""

    def __init__(self, const=None):
        super().__init__()
        self.const = const

    def forward(self, x):
        if self.const is not None:
            return torch.full((x.shape[0], 1), float(self.const))
        return 1.0 + x[:, 3:].sum(dim=1, keepdim=True)


def test_td3_target_is_the_smaller_twin_with_clipped_smoothing_noise():
    a = agent(policy_noise=2.0, noise_clip=0.1, gamma=0.9)
    a.actor_target = Const(0.0)
    a.critic_targets = torch.nn.ModuleList([ActionSum(), ActionSum(const=2.0)])
    n = 2000
    reward, done = torch.zeros(n), torch.zeros(n)
    done[: n // 2] = 1.0
    y = a.td_target(reward, torch.zeros(n, *OBS), torch.zeros(n, 3), torch.zeros(n, 3), done)
    # done: no bootstrap; otherwise min(1 + sum(noise), 2) with each noise component in ±0.1
    assert torch.all(y[: n // 2] == 0.0)
    live = y[n // 2 :] / 0.9
    assert live.min() >= 0.7 - 1e-6 and live.max() <= 1.3 + 1e-6
    assert live.std() > 0.05  # the noise is there, clipped (sigma 2 unclipped would spread ±6)
    a.critic_targets = torch.nn.ModuleList([ActionSum(const=3.0), ActionSum(const=2.0)])
    y = a.td_target(reward, torch.zeros(n, *OBS), torch.zeros(n, 3), torch.zeros(n, 3), done)
    assert torch.allclose(y[n // 2 :], torch.full((n // 2,), 1.8))  # the smaller twin


def test_the_frozen_actor_does_not_change_while_the_critics_learn():
    a = agent(policy_delay=1)
    fill(a)
    a.frozen = True
    actor0 = {k: v.clone() for k, v in a.actor.state_dict().items()}
    critic0 = {k: v.clone() for k, v in a.critics.state_dict().items()}
    for _ in range(10):
        assert "actor_loss" not in a.update()
    assert all(torch.equal(v, actor0[k]) for k, v in a.actor.state_dict().items())
    assert not all(torch.equal(v, critic0[k]) for k, v in a.critics.state_dict().items())
    a.frozen = False
    assert "actor_loss" in a.update()
    changed = {k for k, v in a.actor.state_dict().items() if not torch.equal(v, actor0[k])}
    assert changed and all(k.startswith("head.") for k in changed)  # the trunk stays fixed


def test_with_train_trunk_the_actors_tcn_learns_too():
    a = agent(policy_delay=1, train_trunk=True)
    fill(a)
    trunk0 = {k: v.clone() for k, v in a.actor.tcn.state_dict().items()}
    a.update()
    assert not all(torch.equal(v, trunk0[k]) for k, v in a.actor.tcn.state_dict().items())


def test_actions_are_bounded_and_updates_wait_for_the_warm_up():
    a = agent()
    fill(a, n=4)
    assert a.update() is None
    act = a.act(np.zeros(OBS), np.zeros(3), explore=True)
    assert act.shape == (3,) and np.all(np.abs(act) <= 1.0)


def test_a_checkpoint_round_trip_gives_the_same_next_actions_and_updates():
    a = agent(seed=5)
    fill(a)
    for _ in range(5):
        a.update()
    blob = io.BytesIO()
    torch.save(a.state_dict(), blob)
    blob.seek(0)
    b = agent(seed=99)  # other initial weights and generators: all replaced by the checkpoint
    b.load_state_dict(torch.load(blob, weights_only=False))
    obs, prev = np.random.default_rng(7).normal(size=OBS), np.zeros(3)
    np.testing.assert_array_equal(a.act(obs, prev, True), b.act(obs, prev, True))
    la, lb = a.update(), b.update()
    assert la == lb
    np.testing.assert_array_equal(a.act(obs, prev, False), b.act(obs, prev, False))


def test_the_same_seed_gives_the_same_agent():
    a, b = agent(seed=1), agent(seed=1)
    fill(a)
    fill(b)
    assert [a.update() for _ in range(3)] == [b.update() for _ in range(3)]
    assert (
        agent(seed=2).act(np.ones(OBS), np.zeros(3), False).tolist()
        != agent(seed=1).act(np.ones(OBS), np.zeros(3), False).tolist()
    )


# ---- curriculum ----------------------------------------------------------------------------
def curriculum(window=4, threshold=0.75) -> Curriculum:
    return Curriculum(
        CurriculumParams(
            levels=[
                {"pairs": [("cylinder", "square_prism")]},
                {"pairs": [("cylinder", "cylinder"), ("hex_prism", "hex_prism")]},
                {"pairs": [("cuboid", "cuboid")]},
            ],
            window=window,
            threshold=threshold,
        )
    )


def test_the_curriculum_advances_when_the_windows_success_reaches_the_threshold():
    c = curriculum()
    assert [c.record(s) for s in (True, True, True)] == [False] * 3  # window not yet full
    assert c.record(False)  # 3 of 4 = 0.75: advance
    assert c.level == 1 and c.pairs == [("cylinder", "cylinder"), ("hex_prism", "hex_prism")]
    assert [c.record(s) for s in (True, False, True, False, True, False)] == [False] * 6
    assert c.level == 1  # 50 %: stays
    for s in (True, True, True):
        c.record(s)
    assert c.level == 2 and c.started_at == [0, 4, 12]
    for _ in range(10):
        assert not c.record(True)  # the last level is kept
    state = c.state_dict()
    d = curriculum()
    d.load_state_dict(state)
    assert d.level == 2 and d.started_at == c.started_at


def test_a_curriculum_level_may_not_list_a_pair_twice():
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="level 1 lists a pair twice"):
        CurriculumParams(levels=[{"pairs": [("cylinder", "cylinder"), ("cylinder", "cylinder")]}])
