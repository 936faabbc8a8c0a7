"""The tables' interval estimates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from insertctl.stats import mean_interval, wilson


@pytest.mark.parametrize(
    "k,n,lo,hi",
    [
        (0, 10, 0.0, 0.2775),
        (5, 10, 0.2366, 0.7634),
        (10, 10, 0.7225, 1.0),
        (85, 100, 0.7672, 0.9069),
    ],
)
def test_wilson_interval_matches_the_published_formula(k, n, lo, hi):
    got = wilson(k, n)
    assert got == pytest.approx((lo, hi), abs=1e-4)
    assert math.isnan(wilson(0, 0)[0])


def test_the_mean_interval_of_independent_values_is_the_normal_one():
    x = np.random.default_rng(0).normal(5.0, 2.0, 50)
    mean, lo, hi = mean_interval(x)
    half = 1.959963984540054 * x.std(ddof=1) / math.sqrt(50)
    assert (mean, lo, hi) == pytest.approx((x.mean(), x.mean() - half, x.mean() + half))
    assert all(math.isnan(v) for v in mean_interval([]))
    assert mean_interval([3.0])[0] == 3.0 and math.isnan(mean_interval([3.0])[1])


def test_one_value_per_cluster_gives_students_t_interval():
    """CR1 with singleton clusters is s/sqrt(n): the textbook t interval with n - 1 dof."""
    x = np.random.default_rng(1).normal(0.0, 1.0, 12)
    _, lo, hi = mean_interval(x, clusters=np.arange(12))
    want = stats.t.interval(0.95, 11, loc=x.mean(), scale=stats.sem(x))
    assert (lo, hi) == pytest.approx(want)


def test_repeating_values_inside_their_cluster_does_not_narrow_the_interval():
    """Fifteen glances of one grasp are not fifteen grasps: copies within a cluster leave the
    clustered interval as it was, while the independent one shrinks by sqrt(15)."""
    rng = np.random.default_rng(2)
    per_episode = rng.normal(8.0, 3.0, 30)
    once = mean_interval(per_episode, clusters=np.arange(30))
    copies = np.repeat(per_episode, 15)
    clustered = mean_interval(copies, clusters=np.repeat(np.arange(30), 15))
    assert clustered == pytest.approx(once)
    iid = mean_interval(copies)
    assert (iid[2] - iid[1]) < (clustered[2] - clustered[1]) / 3
    _, lo, hi = mean_interval([1.0, 2.0, 3.0], clusters=[7, 7, 7])
    assert math.isnan(lo) and math.isnan(hi)  # one cluster: no spread to measure


def test_cluster_labels_may_come_in_any_order_and_type_but_not_missing():
    rng = np.random.default_rng(3)
    x = rng.normal(size=40)
    episodes = np.repeat(np.arange(8), 5)
    order = rng.permutation(40)
    names = np.array([f"episode-{e * 7}" for e in episodes])
    assert mean_interval(x[order], names[order]) == pytest.approx(mean_interval(x, episodes))
    with pytest.raises(ValueError, match="cluster label is missing"):
        mean_interval([1.0, 2.0], [1.0, float("nan")])
